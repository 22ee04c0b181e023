// A job's area and volume. The loop keeps running totals since the daemon started; a job adds
// what earlier runs stored (a job restored at start-up) to what the totals grew since this run
// first saw the job.
#pragma once

namespace sprayd::history {

struct JobTotals {
    double base_area_ha = 0.0, base_volume_l = 0.0;  // stored by earlier runs
    double ref_area_ha = 0.0, ref_volume_l = 0.0;    // the running totals when first seen
    bool have_ref = false;

    /// Called with each sample's running totals; only the first one is kept.
    void see(double area_total_ha, double volume_total_l) {
        if (have_ref) return;
        ref_area_ha = area_total_ha;
        ref_volume_l = volume_total_l;
        have_ref = true;
    }
    double area_ha(double area_total_ha) const {
        return base_area_ha + (have_ref ? area_total_ha - ref_area_ha : 0.0);
    }
    double volume_l(double volume_total_l) const {
        return base_volume_l + (have_ref ? volume_total_l - ref_volume_l : 0.0);
    }
};

}  // namespace sprayd::history
