#include "record_options.hpp"

#include <cmath>
#include <cstdlib>

#include "usage_error.hpp"

namespace sprayd::tui {

namespace {
std::optional<double> number(const std::string& s) {
    if (s.empty()) return std::nullopt;
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (end != s.c_str() + s.size() || !std::isfinite(v)) return std::nullopt;
    return v;
}
}  // namespace

nlohmann::json parse_product(const std::string& arg) {
    const auto usage = [&]() {
        return Usage("--product: \"" + arg +
                     "\" is not NAME:DOSE[:UNIT] with a dose above 0 (e.g. Roundup:3:l/ha or "
                     "\"Ammonium sulphate:2.5:kg/ha\"; the unit defaults to l/ha)");
    };
    const auto last = arg.rfind(':');
    if (last == std::string::npos || last == 0) throw usage();
    std::string name = arg.substr(0, last), dose = arg.substr(last + 1), unit = "l/ha";
    if (!number(dose)) {  // NAME:DOSE:UNIT
        unit = dose;
        const auto second = name.rfind(':');
        if (second == std::string::npos || second == 0 || unit.empty()) throw usage();
        dose = name.substr(second + 1);
        name = name.substr(0, second);
    }
    const auto d = number(dose);
    if (!d || !(*d > 0.0)) throw usage();
    return {{"name", name}, {"dose", *d}, {"unit", unit}};
}

void add_job_record_options(CLI::App* job, JobRecordOptions& opt) {
    job->add_option("--field", opt.field, "job start: the field's name");
    job->add_option("--crop", opt.crop, "job start: the crop");
    job->add_option("--product", opt.products,
                    "job start: a product and its dose, NAME:DOSE[:UNIT] (unit l/ha unless "
                    "given); repeat for a tank mix");
    job->add_option("--operator", opt.operator_name,
                    "job start: who sprays (default: the user connecting)");
    job->add_option("--water-lha", opt.water_lha, "job start: the water rate, L/ha")
        ->check(CLI::Range(0.001, 5000.0));
    job->add_option("--note", opt.note, "job start: a note for the record");
}

void put_job_record(const JobRecordOptions& opt, nlohmann::json& req) {
    if (!opt.field.empty()) req["field"] = opt.field;
    if (!opt.crop.empty()) req["crop"] = opt.crop;
    if (!opt.operator_name.empty()) req["operator"] = opt.operator_name;
    if (!opt.note.empty()) req["note"] = opt.note;
    if (opt.water_lha) req["water_lha"] = *opt.water_lha;
    if (!opt.products.empty()) {
        nlohmann::json list = nlohmann::json::array();
        for (const auto& p : opt.products)
            list.push_back(parse_product(p));
        req["products"] = std::move(list);
    }
}

}  // namespace sprayd::tui
