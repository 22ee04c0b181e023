// The time log of the ISOXML export: TLG00001.XML declares the slots, TLG00001.BIN holds a
// record per stored position (docs/RECORD.md).
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "record/coverage.hpp"
#include "record/isoxml_parts.hpp"

namespace sprayd::record::isoxml {

namespace {

// The header's values, in the order of their index in each record: the condensed work states
// of sections 17-32 (DDI 162) after the others, where the boom has them.
struct Slot {
    std::uint16_t ddi;
    const std::string& det;
};
const Slot kSlots[] = {
    {kSetpointVolumePerArea, kDetBoom}, {kActualVolumePerArea, kDetBoom},
    {kActualWorkState, kDetBoom},       {kCondensedWorkState1_16, kDetBoom},
    {kActualSpeed, kDetDevice},         {kTotalVolume, kDetDevice},
    {kTotalArea, kDetDevice},
};
constexpr int kFirstMoreSections = static_cast<int>(std::size(kSlots));  // the slot of DDI 162

std::vector<Slot> value_slots(const JobData& job) {
    std::vector<Slot> out(std::begin(kSlots), std::end(kSlots));
    for (int g = 1; g < condensed_work_state_groups(job.boom.sections()); ++g)
        out.push_back({condensed_work_state_ddi(g), kDetBoom});
    return out;
}

struct Running {
    double area_m2 = 0.0, volume_l = 0.0;
};

// The ground the open sections swept up to each position and the volume on it (each step at
// the rate of the position it starts from), as the as-applied map measures its strips; nothing
// across a gap in the fix.
std::vector<Running> running_totals(const JobData& job, const LocalProjection& plane) {
    std::vector<Running> out(job.positions.size());
    std::optional<Pose> last;
    double heading = 0.0;
    Running sum;
    for (std::size_t i = 0; i < job.positions.size(); ++i) {
        const auto& p = job.positions[i];
        if (p.fix < 2 || !p.lat_deg || !p.lon_deg) {
            last.reset();
            out[i] = sum;
            continue;
        }
        const Xy at = plane.to_local({*p.lat_deg, *p.lon_deg});
        heading = heading_at(at, p.track_deg, last, heading);
        const Pose pose{at, heading};
        if (last) {
            const auto& a = job.positions[i - 1];
            for (int s = 0; s < job.boom.sections(); ++s) {
                if ((a.sections >> s & 1u) == 0) continue;
                for (const Ring& r : sweep_section(job.boom, *last, pose, s)) {
                    const double m2 = ring_area_m2(r);
                    sum.area_m2 += m2;
                    sum.volume_l += a.actual_rate_lha * m2 / 1e4;
                }
            }
        }
        last = pose;
        out[i] = sum;
    }
    return out;
}

// A slot where every position with a fix has the value: a record cannot say "unknown" but for
// the whole position (status 0), and a 2D fix's altitude written as 0 would be made up.
PositionSlots slots_of(const JobData& job) {
    PositionSlots s{true, true, true, true};
    bool any = false;
    for (const auto& p : job.positions) {
        if (p.fix < 2 || !p.lat_deg || !p.lon_deg) continue;
        any = true;
        s.up = s.up && p.alt_m.has_value();
        s.hdop = s.hdop && p.hdop.has_value();
        s.satellites = s.satellites && p.satellites.has_value();
    }
    if (!any) s.up = s.hdop = s.satellites = false;
    return s;
}

Element header(const PositionSlots& s, const std::vector<Slot>& values) {
    Element tim("TIM");
    tim.set("A", "").set("D", "4");  // Start in the records; type 4, effective
    Element ptn("PTN");
    ptn.set("A", "").set("B", "");  // an empty attribute: the value is in each record
    if (s.up) ptn.set("C", "");
    if (s.status) ptn.set("D", "");
    if (s.hdop) ptn.set("F", "");
    if (s.satellites) ptn.set("G", "");
    tim.add(std::move(ptn));
    for (const auto& slot : values)
        tim.add(Element("DLV").set("A", ddi_hex(slot.ddi)).set("B", "").set("C", slot.det));
    return tim;
}

// Sections 16 g + 1 to 16 g + 16 of `n`, 2 bits each from the lowest: 1 open, 0 closed, 3 not
// installed.
std::int32_t condensed_work_state(std::uint32_t sections, int n, int g) {
    std::uint32_t v = 0;
    for (int k = 0; k < 16; ++k) {
        const int s = 16 * g + k;
        const std::uint32_t state = s < n && s < 32 ? (sections >> s & 1u) : 3u;
        v |= state << (2 * k);
    }
    return static_cast<std::int32_t>(v);
}

TlgPosition position_of(const history::PositionRow& p) {
    TlgPosition out;  // without a fix: 0 and 0 with status 0, nothing made up
    if (p.fix < 2 || !p.lat_deg || !p.lon_deg) return out;
    out.north_1e7deg = to_int32(*p.lat_deg * 1e7);
    out.east_1e7deg = to_int32(*p.lon_deg * 1e7);
    out.up_mm = to_int32(p.alt_m.value_or(0.0) * 1000.0);
    out.status = 1;  // GNSS fix
    out.hdop_0_1 = static_cast<std::uint16_t>(
        std::clamp(std::lround(p.hdop.value_or(0.0) * 10.0), 0L, 65535L));
    out.satellites = static_cast<std::uint8_t>(std::clamp(p.satellites.value_or(0), 0, 255));
    return out;
}
}  // namespace

std::int32_t to_int32(double v) {
    constexpr double lo = std::numeric_limits<std::int32_t>::min();
    constexpr double hi = std::numeric_limits<std::int32_t>::max();
    return static_cast<std::int32_t>(std::llround(std::clamp(v, lo, hi)));
}

TimeLog time_log(const JobData& job, const AsApplied& map) {
    TimeLog out;
    const PositionSlots slots = slots_of(job);
    out.header = header(slots, value_slots(job));
    const int groups = condensed_work_state_groups(job.boom.sections());
    const std::vector<Running> totals = running_totals(job, map.projection);
    out.bin.reserve(job.positions.size() * 64);
    TlgRecord r;
    for (std::size_t i = 0; i < job.positions.size(); ++i) {
        const auto& p = job.positions[i];
        r.time = local_stamp(p.t_ms);
        r.position = position_of(p);
        r.values.clear();
        r.values.emplace_back(0, to_int32(p.target_rate_lha * kRaw_per_lha));
        r.values.emplace_back(1, to_int32(p.actual_rate_lha * kRaw_per_lha));
        const std::uint32_t mask =
            job.boom.sections() >= 32 ? ~0u : (1u << job.boom.sections()) - 1u;
        r.values.emplace_back(2, (p.sections & mask) != 0 ? 1 : 0);
        r.values.emplace_back(3, condensed_work_state(p.sections, job.boom.sections(), 0));
        if (p.speed_kmh) r.values.emplace_back(4, to_int32(*p.speed_kmh / 3.6 * 1000.0));
        r.values.emplace_back(5, to_int32(totals[i].volume_l));
        r.values.emplace_back(6, to_int32(totals[i].area_m2));
        for (int g = 1; g < groups; ++g)
            r.values.emplace_back(static_cast<std::uint8_t>(kFirstMoreSections + g - 1),
                                  condensed_work_state(p.sections, job.boom.sections(), g));
        append_record(out.bin, slots, r);
    }
    out.records = job.positions.size();
    return out;
}

}  // namespace sprayd::record::isoxml
