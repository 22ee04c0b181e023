#include "calibrate/result_io.hpp"

#include <toml++/toml.h>

#include <sstream>
#include <stdexcept>
#include <utility>

namespace sprayd::calibrate {

using nlohmann::json;

namespace {

// The estimates in the order the protocol lists them.
template <class R, class F>
void each_estimate(R& r, F&& f) {
    f("km_open", r.km_open);
    f("km_close", r.km_close);
    f("c0_open", r.c0_open);
    f("c1_open", r.c1_open);
    f("c0_close", r.c0_close);
    f("c1_close", r.c1_close);
    f("delay_open_s", r.delay_open_s);
    f("delay_close_s", r.delay_close_s);
    f("lag_s", r.lag_s);
    f("alpha", r.alpha);
    f("beta", r.beta);
    f("gamma", r.gamma);
    f("ripple_hz", r.ripple_hz);
}

}  // namespace

json to_json(const Result& r) {
    json j = json::object();
    json refused = json::object();
    each_estimate(r, [&](const char* k, const Estimate& e) {
        if (!e.ok()) {
            refused[k] = e.refused;
            return;
        }
        j[k] = e.value;
        j[std::string(k) + "_sd"] = e.sd;
    });
    if (!refused.empty()) j["refused"] = refused;
    if (r.e_max > 0.0) {
        j["e_max"] = r.e_max;
        j["suggested"] = {{"E", r.suggested.E}, {"a", r.suggested.a}, {"hhat", r.suggested.hhat_s}};
    }
    j["angle_reference"] = r.angle_reference;
    j["lag_at_bar"] = r.lag_at_bar;
    j["duration_s"] = r.duration_s;
    j["notes"] = r.notes;
    return j;
}

Result result_from_json(const json& j) {
    Result r;
    each_estimate(r, [&](const char* k, Estimate& e) {
        const std::string sd = std::string(k) + "_sd";
        if (j.contains(k) && j[k].is_number()) {
            e = {j[k].get<double>(), j.value(sd, 0.0), {}};
        } else {
            const json ref = j.value("refused", json::object());
            e = Estimate::refuse(ref.value(k, std::string("not in the stored calibration")));
        }
    });
    r.e_max = j.value("e_max", 0.0);
    if (j.contains("suggested") && j["suggested"].is_object()) {
        const json& s = j["suggested"];
        r.suggested = {s.value("E", 0.0), s.value("a", 0.0), s.value("hhat", 0.0)};
    }
    r.angle_reference = j.value("angle_reference", false);
    r.lag_at_bar = j.value("lag_at_bar", 0.0);
    r.duration_s = j.value("duration_s", 0.0);
    if (j.contains("notes") && j["notes"].is_array())
        for (const auto& n : j["notes"])
            if (n.is_string()) r.notes.push_back(n.get<std::string>());
    return r;
}

std::string to_toml(const Stored& s) {
    toml::table result;
    const json j = to_json(s.result);
    for (const auto& [k, v] : j.items()) {
        if (v.is_number()) result.insert(k, v.get<double>());
        if (v.is_boolean()) result.insert(k, v.get<bool>());
    }
    if (j.contains("suggested")) {
        toml::table sg;
        for (const auto& [k, v] : j["suggested"].items())
            sg.insert(k, v.get<double>());
        result.insert("suggested", std::move(sg));
    }
    if (j.contains("refused")) {
        toml::table rf;
        for (const auto& [k, v] : j["refused"].items())
            rf.insert(k, v.get<std::string>());
        result.insert("refused", std::move(rf));
    }
    toml::array notes;
    for (const auto& n : s.result.notes)
        notes.push_back(n);
    result.insert("notes", std::move(notes));
    toml::table doc;
    doc.insert("when", s.when);
    doc.insert("by", s.by);
    doc.insert("result", std::move(result));
    std::ostringstream out;
    out << "# The valve and circuit `sprayctl calibrate` measured, confirmed by " << s.by
        << ".\n# sprayd reads it at start-up over [design] (docs/CALIBRATE.md); "
           "`sprayctl calibrate --forget` removes it.\n"
        << doc << "\n";
    return out.str();
}

Stored load_stored(const std::string& path) {
    toml::table doc;
    try {
        doc = toml::parse_file(path);
    } catch (const toml::parse_error& e) {
        throw std::runtime_error(path + ": not a calibration file (" +
                                 std::string(e.description()) +
                                 "); remove it with `sprayctl calibrate --forget`");
    }
    Stored s;
    s.when = doc["when"].value_or(std::string());
    s.by = doc["by"].value_or(std::string());
    const toml::table* res = doc["result"].as_table();
    if (res == nullptr)
        throw std::runtime_error(path + " has no [result] table; remove it with `sprayctl "
                                        "calibrate --forget` and calibrate again");
    json j = json::object();
    auto to_json_value = [](const toml::node& n) -> json {
        if (auto v = n.value<double>()) return *v;
        if (auto b = n.value<bool>()) return *b;
        if (auto t = n.value<std::string>()) return *t;
        return nullptr;
    };
    for (const auto& [k, v] : *res) {
        if (const toml::table* t = v.as_table()) {
            json sub = json::object();
            for (const auto& [k2, v2] : *t)
                sub[std::string(k2.str())] = to_json_value(v2);
            j[std::string(k.str())] = sub;
        } else if (const toml::array* a = v.as_array()) {
            json arr = json::array();
            for (const auto& e : *a)
                arr.push_back(to_json_value(e));
            j[std::string(k.str())] = arr;
        } else {
            j[std::string(k.str())] = to_json_value(v);
        }
    }
    s.result = result_from_json(j);
    return s;
}

}  // namespace sprayd::calibrate
