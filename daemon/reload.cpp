#include "reload.hpp"

#include <toml++/toml.h>

#include <fstream>
#include <map>
#include <sstream>

#include "config/settings.hpp"

namespace sprayd::daemon {

namespace {
std::string read_text(const std::string& file) {
    std::ifstream in(file);
    if (!in) return "";
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// Every value of a TOML document by its dotted key, as text (tables flattened, arrays whole).
void flatten(const toml::table& t, const std::string& prefix,
             std::map<std::string, std::string>& out) {
    for (const auto& [k, v] : t) {
        const std::string key =
            prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
        if (const auto* sub = v.as_table()) {
            flatten(*sub, key, out);
            continue;
        }
        std::ostringstream ss;
        v.visit([&ss](const auto& x) { ss << x; });
        out[key] = ss.str();
    }
}

std::map<std::string, std::string> keys_of(const std::string& text) {
    std::map<std::string, std::string> out;
    try {
        flatten(toml::parse(text), "", out);
    } catch (const toml::parse_error&) {
    }
    return out;
}

// A key that may change while the loop runs, and how to take it from the new configuration.
struct LiveKey {
    const char* key;
    double& (*field)(DaemonConfig&);
};
const LiveKey kLive[] = {
    {"daemon.slow_client_timeout_s",
     [](DaemonConfig& c) -> double& { return c.slow_client_timeout_s; }},
    {"regulation.nudge_pct", [](DaemonConfig& c) -> double& { return c.regulation.nudge_pct; }},
    {"gains.h_max_s", [](DaemonConfig& c) -> double& { return c.gains.h_max_s; }},
    {"gains.delta_max_v", [](DaemonConfig& c) -> double& { return c.gains.delta_max_v; }},
};
}  // namespace

ConfigReloader::ConfigReloader(std::string file, DaemonConfig& running)
    : file_(std::move(file)), running_(running), text_(read_text(file_)) {}

ReloadResult ConfigReloader::reload() {
    ReloadResult r;
    if (file_.empty()) {
        r.problem =
            "sprayd started with the built-in defaults (no configuration file); "
            "restart it with --config FILE to use one";
        return r;
    }
    const std::string text = read_text(file_);
    DaemonConfig fresh;
    try {
        fresh = parse_daemon_config(text, file_);
    } catch (const config::ConfigError& e) {
        r.problem = e.what();
        return r;
    }
    r.valid = true;
    const auto before = keys_of(text_), after = keys_of(text);
    std::map<std::string, bool> changed;  // keys set, removed or changed
    for (const auto& [k, v] : after)
        if (auto it = before.find(k); it == before.end() || it->second != v) changed[k] = true;
    for (const auto& [k, v] : before)
        if (!after.count(k)) changed[k] = true;
    for (const auto& [k, unused] : changed) {
        const LiveKey* live = nullptr;
        for (const auto& l : kLive)
            if (k == l.key) live = &l;
        if (live == nullptr) {
            r.restart.push_back(k);
            continue;
        }
        double& now = live->field(running_);
        const double was = now;
        now = live->field(fresh);
        r.applied.push_back(k + " = " + config::format_number(now) + " (was " +
                            config::format_number(was) + ")");
    }
    text_ = text;
    return r;
}

std::vector<std::string> ConfigReloader::describe(const ReloadResult& r, const std::string& file) {
    std::vector<std::string> lines;
    if (!r.valid) {
        lines.push_back("reload: the configuration was not changed: " + r.problem);
        return lines;
    }
    if (r.applied.empty() && r.restart.empty())
        lines.push_back("reload: " + file + " has no change");
    for (const auto& a : r.applied)
        lines.push_back("reload: applied " + a);
    if (!r.restart.empty()) {
        std::string keys;
        for (const auto& k : r.restart)
            keys += (keys.empty() ? "" : ", ") + k;
        lines.push_back("reload: changed in " + file +
                        " but applied only by a restart "
                        "(systemctl restart sprayd): " +
                        keys);
    }
    return lines;
}

}  // namespace sprayd::daemon
