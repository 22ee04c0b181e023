// TASKDATA.XML of the ISOXML export: the task with its field, crop, operator and products,
// the sprayer's device description and the job's totals (docs/RECORD.md).
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <optional>

#include "record/isoxml_parts.hpp"
#include "version.hpp"

namespace sprayd::record::isoxml {

namespace {
// ISO 11783-5 NAME: self-configurable, industry group 2 (agriculture), device class 6
// (sprayers), function 128; sprayd has no manufacturer code of its own (0), identity 1.
constexpr const char* kClientName = "A00C800000000001";
// The localization label: language "en", metric units, the last byte reserved (FF).
constexpr const char* kLocalization = "656E00000000FF";

std::string hex56(std::uint64_t v) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%014llX",
                  static_cast<unsigned long long>(v & 0xFFFFFFFFFFFFFFull));
    return buf;
}

// The structure label changes when the boom does (FNV-1a of its widths and the antenna).
std::string structure_label(const BoomGeometry& g) {
    std::uint64_t h = 1469598103934665603ull;
    auto mix = [&](double v) {
        const auto mm = static_cast<std::uint64_t>(to_int32(v * 1000.0));
        for (int i = 0; i < 4; ++i) {
            h ^= (mm >> (8 * i)) & 0xFFu;
            h *= 1099511628211ull;
        }
    };
    for (double w : g.section_widths_m)
        mix(w);
    mix(g.antenna_forward_m);
    mix(g.antenna_right_m);
    return hex56(h);
}

struct ObjectIds {
    int next = 100;  // DPD, DPT and DVP object ids, after the elements' (1, 2, 3 and 4 on)
    int take() { return next++; }
};

struct Presentation {
    int id;
    double scale;
    int decimals;
    const char* unit;
};

Element element(const std::string& id, int object, int type, const std::string& name, int number,
                int parent) {
    Element det("DET");
    det.set("A", id).set("B", std::to_string(object)).set("C", std::to_string(type));
    det.set("D", name).set("E", std::to_string(number)).set("F", std::to_string(parent));
    return det;
}

void process_data(Element& dvc, Element& det, ObjectIds& ids, std::uint16_t ddi, int triggers,
                  const std::string& name, const Presentation* vp) {
    const int id = ids.take();
    Element dpd("DPD");
    dpd.set("A", std::to_string(id)).set("B", ddi_hex(ddi)).set("C", "1");  // default set
    dpd.set("D", std::to_string(triggers)).set("E", name);
    if (vp) dpd.set("F", std::to_string(vp->id));
    dvc.add(std::move(dpd));
    det.add(Element("DOR").set("A", std::to_string(id)));
}

void property(Element& dvc, Element& det, ObjectIds& ids, std::uint16_t ddi, double value_mm,
              const std::string& name, const Presentation& vp) {
    const int id = ids.take();
    dvc.add(Element("DPT")
                .set("A", std::to_string(id))
                .set("B", ddi_hex(ddi))
                .set("C", std::to_string(to_int32(value_mm)))
                .set("D", name)
                .set("E", std::to_string(vp.id)));
    det.add(Element("DOR").set("A", std::to_string(id)));
}

std::string decimal(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

// DVC: the sprayer (DET-1: speed and totals), its boom (DET-2: rates and work states, its
// width), the GNSS antenna (DET-3: its offset from the boom's centre) and the sections.
Element device(const JobData& job) {
    Element dvc("DVC");
    dvc.set("A", "DVC1").set("B", "sprayd sprayer").set("C", std::string(release()));
    dvc.set("D", kClientName).set("F", structure_label(job.boom)).set("G", kLocalization);
    ObjectIds ids{std::max(100, 4 + job.boom.sections())};
    const Presentation rate{ids.take(), 1.0 / kRaw_per_lha, 1, "l/ha"};
    const Presentation speed{ids.take(), 0.0036, 1, "km/h"};
    const Presentation litres{ids.take(), 1.0, 0, "l"};
    const Presentation hectares{ids.take(), 1e-4, 2, "ha"};
    const Presentation metres{ids.take(), 1e-3, 2, "m"};
    std::vector<Element> dets;
    Element dev = element(kDetDevice, 1, 1, "sprayer", 0, 0);
    Element boom = element(kDetBoom, 2, 2, "boom", 1, 1);
    Element antenna = element(kDetAntenna, 3, 7, "GNSS antenna", 2, 1);
    process_data(dvc, dev, ids, kActualSpeed, 1 | 8, "speed", &speed);
    process_data(dvc, dev, ids, kTotalVolume, 16, "total volume", &litres);
    process_data(dvc, dev, ids, kTotalArea, 16, "total area", &hectares);
    process_data(dvc, boom, ids, kSetpointVolumePerArea, 1 | 8, "target rate", &rate);
    process_data(dvc, boom, ids, kActualVolumePerArea, 1 | 8, "applied rate", &rate);
    process_data(dvc, boom, ids, kActualWorkState, 8, "work state", nullptr);
    for (int g = 0; g < std::max(1, condensed_work_state_groups(job.boom.sections())); ++g)
        process_data(dvc, boom, ids, condensed_work_state_ddi(g), 8,
                     "sections " + std::to_string(16 * g + 1) + "-" + std::to_string(16 * g + 16),
                     nullptr);
    property(dvc, boom, ids, kActualWorkingWidth, job.boom.width_m() * 1000.0, "width", metres);
    property(dvc, boom, ids, kOffsetX, 0.0, "offset forward", metres);
    property(dvc, boom, ids, kOffsetY, 0.0, "offset right", metres);
    property(dvc, antenna, ids, kOffsetX, job.boom.antenna_forward_m * 1000.0, "offset forward",
             metres);
    property(dvc, antenna, ids, kOffsetY, job.boom.antenna_right_m * 1000.0, "offset right",
             metres);
    dets.push_back(std::move(dev));
    dets.push_back(std::move(boom));
    dets.push_back(std::move(antenna));
    for (int s = 0; s < job.boom.sections(); ++s) {
        Element sec =
            element(det_section(s), 4 + s, 4, "section " + std::to_string(s + 1), 3 + s, 2);
        const double centre_m =
            (job.boom.left_edge_m(s) + job.boom.left_edge_m(s + 1)) / 2.0;  // right of centre
        property(dvc, sec, ids, kActualWorkingWidth,
                 job.boom.section_widths_m[static_cast<std::size_t>(s)] * 1000.0, "width", metres);
        property(dvc, sec, ids, kOffsetX, 0.0, "offset forward", metres);
        property(dvc, sec, ids, kOffsetY, centre_m * 1000.0, "offset right", metres);
        dets.push_back(std::move(sec));
    }
    for (const Presentation& vp : {rate, speed, litres, hectares, metres})
        dvc.add(Element("DVP")
                    .set("A", std::to_string(vp.id))
                    .set("B", "0")
                    .set("C", decimal(vp.scale))
                    .set("D", std::to_string(vp.decimals))
                    .set("E", vp.unit));
    // The elements first, then the process data, properties and presentations they refer to.
    dvc.children.insert(dvc.children.begin(), std::make_move_iterator(dets.begin()),
                        std::make_move_iterator(dets.end()));
    return dvc;
}

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

// A dose in l/ha or kg/ha as the DDI of a set-point rate and its value; none for other units.
std::optional<std::pair<std::uint16_t, std::int32_t>> dose_ddi(const history::Product& p) {
    const std::string u = lower(p.unit);
    if (u == "l/ha") return std::pair{kSetpointVolumePerArea, to_int32(p.dose * kRaw_per_lha)};
    if (u == "kg/ha") return std::pair{kSetpointMassPerArea, to_int32(p.dose * kRaw_per_kgha)};
    return std::nullopt;
}
// The products allocated to the boom: the job's, then the water it carries them in, a product
// of its own at its rate (ISO 11783-10 has no attribute for a carrier's rate).
std::vector<history::Product> allocated_products(const history::JobRecord& r) {
    std::vector<history::Product> out = r.products;
    if (r.water_lha) out.push_back({"water", *r.water_lha, "l/ha"});
    return out;
}

// A comment allocation's free text (CAN C) holds at most 32 characters.
constexpr std::size_t kMaxFreeComment = 32;

// The first `n` characters of UTF-8 text (no character cut in two).
std::string first_code_points(const std::string& text, std::size_t n) {
    std::size_t at = 0;
    for (std::size_t count = 0; at < text.size() && count < n; ++count) {
        ++at;
        while (at < text.size() && (static_cast<unsigned char>(text[at]) & 0xC0u) == 0x80u)
            ++at;  // a continuation byte
    }
    return text.substr(0, at);
}
}  // namespace

Element task_data(const JobData& job, std::size_t bin_bytes) {
    Element root("ISO11783_TaskData");
    root.set("VersionMajor", "4").set("VersionMinor", "3");
    root.set("ManagementSoftwareManufacturer", "sprayd")
        .set("ManagementSoftwareVersion", std::string(release()));
    root.set("TaskControllerManufacturer", "sprayd")
        .set("TaskControllerVersion", std::string(release()));
    root.set("DataTransferOrigin", "2");  // from the task controller
    if (job.record.crop) root.add(Element("CTP").set("A", "CTP1").set("B", *job.record.crop));
    root.add(device(job));
    if (job.record.field) {
        Element pfd("PFD");
        pfd.set("A", "PFD1").set("C", *job.record.field);
        pfd.set("D", std::to_string(std::max<std::int64_t>(0, std::llround(job.area_ha * 1e4))));
        if (job.record.crop) pfd.set("G", "CTP1");
        root.add(std::move(pfd));
    }
    const std::vector<history::Product> products = allocated_products(job.record);
    for (std::size_t i = 0; i < products.size(); ++i)
        root.add(Element("PDT").set("A", "PDT" + std::to_string(i + 1)).set("B", products[i].name));
    Element tsk("TSK");
    tsk.set("A", "TSK1").set("B", job.record.name);
    if (job.record.field) tsk.set("E", "PFD1");
    if (job.record.operator_name) tsk.set("F", "WKR1");
    tsk.set("G", job.stopped_ms ? "4" : "2");  // completed, or running
    Element tim("TIM");
    tim.set("A", local_datetime(job.started_ms));
    if (job.stopped_ms) tim.set("B", local_datetime(*job.stopped_ms));
    tim.set("D", "4");  // effective
    tim.add(Element("DLV")
                .set("A", ddi_hex(kTotalVolume))
                .set("B", std::to_string(to_int32(job.volume_l)))
                .set("C", kDetDevice));
    tim.add(Element("DLV")
                .set("A", ddi_hex(kTotalArea))
                .set("B", std::to_string(to_int32(job.area_ha * 1e4)))
                .set("C", kDetDevice));
    tsk.add(std::move(tim));
    for (std::size_t i = 0; i < products.size(); ++i) {
        Element pan("PAN");
        pan.set("A", "PDT" + std::to_string(i + 1));
        if (const auto d = dose_ddi(products[i])) {
            pan.set("B", ddi_hex(d->first)).set("C", std::to_string(d->second));
        }
        pan.set("E", kDetBoom);
        Element asp("ASP");
        asp.set("A", local_datetime(job.started_ms));
        if (job.stopped_ms) asp.set("B", local_datetime(*job.stopped_ms));
        asp.set("D", "4");
        pan.add(std::move(asp));
        tsk.add(std::move(pan));
    }
    if (job.record.note && !job.record.note->empty())
        tsk.add(Element("CAN").set("C", first_code_points(*job.record.note, kMaxFreeComment)));
    tsk.add(Element("TLG")
                .set("A", kTimeLogName)
                .set("B", std::to_string(bin_bytes))
                .set("C", "1"));  // binary
    root.add(std::move(tsk));
    if (job.record.operator_name)
        root.add(Element("WKR").set("A", "WKR1").set("B", *job.record.operator_name));
    return root;
}

}  // namespace sprayd::record::isoxml
