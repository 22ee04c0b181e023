#include "record_fetch.hpp"

#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "client.hpp"
#include "record/job_wire.hpp"

namespace sprayd::tui {

using nlohmann::json;

namespace {
// "sprayctl export: job 3, 12000 of 180000 positions (7 %)", at most once a second.
class FetchProgress {
  public:
    FetchProgress(bool on, std::int64_t job, std::int64_t total)
        : on_(on), job_(job), total_(total), next_(clock::now() + std::chrono::seconds(1)) {}
    ~FetchProgress() {
        if (shown_) std::fprintf(stderr, "\n");
    }
    FetchProgress(const FetchProgress&) = delete;
    FetchProgress& operator=(const FetchProgress&) = delete;
    void update(std::size_t positions) {
        if (!on_ || clock::now() < next_) return;
        next_ = clock::now() + std::chrono::seconds(1);
        const auto n = static_cast<long long>(positions);
        std::fprintf(stderr, "\rsprayctl export: job %lld, %lld of %lld positions (%.0f %%)",
                     static_cast<long long>(job_), n, static_cast<long long>(total_),
                     total_ > 0 ? 100.0 * static_cast<double>(n) / static_cast<double>(total_)
                                : 100.0);
        shown_ = true;
    }

  private:
    using clock = std::chrono::steady_clock;
    bool on_;
    std::int64_t job_, total_;
    clock::time_point next_;
    bool shown_ = false;
};

void take_rows(const json& m, record::JobData& job) {
    if (const auto it = m.find("positions"); it != m.end())
        for (const auto& p : *it)
            job.positions.push_back(record::position_from_wire(p));
    if (const auto it = m.find("events"); it != m.end())
        for (const auto& e : *it)
            job.events.push_back(record::event_from_wire(e));
    if (const auto it = m.find("alarms"); it != m.end())
        for (const auto& a : *it)
            job.alarms.push_back(record::alarm_from_wire(a));
}
}  // namespace

record::JobData fetch_job(const std::string& socket, std::int64_t job_id, bool progress) {
    Client c(socket, 30.0);
    const json r = c.request({{"class", "job_export"}, {"job", job_id}});
    if (r.value("class", "") == "error") throw std::runtime_error(r.value("message", r.dump()));
    if (r.value("class", "") != "job_export" || !r.contains("job"))
        throw std::runtime_error("sprayd does not know job_export (an older sprayd?): " +
                                 r.dump());
    record::JobData job = record::record_from_wire(r["job"]);
    const auto total = r.value("source_rows", std::int64_t{0});
    job.positions.reserve(static_cast<std::size_t>(std::max<std::int64_t>(total, 0)));
    FetchProgress p(progress, job_id, total);
    for (;;) {
        const auto m = c.next_message(30.0);
        if (!m) throw ConnectError("sprayd sent nothing for 30 s during the job's export");
        const std::string cls = m->value("class", "");
        if (cls == "job_rows") {
            take_rows(*m, job);
            p.update(job.positions.size());
        } else if (cls == "export_end") {
            if (m->contains("error"))
                throw std::runtime_error("the export stopped after " +
                                         std::to_string(job.positions.size()) +
                                         " positions: " + (*m)["error"].get<std::string>());
            return job;
        }
    }
}

}  // namespace sprayd::tui
