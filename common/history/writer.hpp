// The history writer: one thread that owns the database connection, fed through an inbox by
// the daemon (samples from the control loop's queue, events from the socket server). Commits
// are batched, at most `commit_interval_s` apart. Nothing here can hold up control: the inbox
// is the only thing the daemon touches, briefly, under a mutex the writer never holds while it
// talks to SQLite. When the disk is full or the file is locked, rows wait in a bounded backlog;
// beyond it the oldest are dropped and counted.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "history/job_record.hpp"
#include "history/sqlite.hpp"

namespace sprayd::history {

struct SampleRow {
    std::int64_t t_ms = 0;
    double pressure_bar = 0, setpoint_bar = 0, speed_kmh = 0, valve_deg = 0, voltage_v = 0;
    int mode = 0;
    std::uint32_t sections = 0;
    double target_rate_lha = 0, actual_rate_lha = 0;
    // Totals since the daemon started (not stored per sample; they advance the running job).
    double area_ha_total = 0, volume_l_total = 0;
};

struct EventRow {
    std::int64_t t_ms = 0;
    std::string kind, actor;
    std::optional<std::string> old_value, new_value, note;
};

struct WriterConfig {
    std::string path;
    double commit_interval_s = 0.5;
    int busy_timeout_ms = 50;  // a lock held longer: try again next commit, never wait
    double samples_days = 7.0;
    double seconds_days = 90.0;
    double minutes_days = 3650.0;
    int prune_batch = 2000;                 // rows per prune step, so that no commit grows long
    std::size_t max_backlog_rows = 120000;  // samples kept while the disk cannot take them
};

struct WriterStatus {
    bool open = false;    // a database is open
    bool ok = true;       // the last commit went through
    std::string problem;  // why not
    std::uint64_t rows_written = 0, rows_dropped = 0, commits = 0, failures = 0;
    std::size_t backlog = 0;                  // samples waiting
    std::optional<std::string> set_aside_as;  // a corrupt file found at start-up, renamed
    /// The background integrity check: "running", "ok", "damaged" or "stopped" (not run to
    /// its end); empty before start(). Damage keeps `ok` false and says so in `problem`.
    std::string check;
    std::string path;
};

/// What the database remembers from the last run.
struct Restored {
    std::map<std::string, std::string> state;  // setpoint_bar, rate_lha, gains_E, ...
    struct Job {
        std::int64_t id = 0;
        std::string name;
        std::int64_t started_ms = 0;
        double area_ha = 0, volume_l = 0;
    };
    std::optional<Job> open_job;
    std::optional<std::int64_t> last_sample_ms;
};

class Writer {
  public:
    explicit Writer(WriterConfig c);
    ~Writer();
    Writer(const Writer&) = delete;
    Writer& operator=(const Writer&) = delete;

    /// Takes the database for this writer alone (an exclusive lock on `<path>.lock`, held
    /// until the writer is destroyed), then opens the file, setting a corrupt one aside. Never
    /// throws: a file that cannot be opened, or that another sprayd holds, leaves the writer
    /// without a database (status().open false, problem says why and names the other
    /// process), and the rows are counted as dropped.
    void open();
    const Restored& restored() const { return restored_; }

    /// Starts the writer thread, and the integrity check (PRAGMA quick_check on a connection
    /// of its own, at low priority) beside it: on a large file that takes long, and nothing
    /// waits for it. Damage found is reported through status() and marked for the next
    /// start-up to set the file aside.
    void start();
    /// Commits what is left (one last try) and stops the threads (an unfinished check is
    /// interrupted).
    void stop();

    // The daemon's side: thread-safe, never block on the database.
    void add_samples(const std::vector<SampleRow>& rows);
    void add_event(EventRow e);
    void alarm_raised(const std::string& code, std::int64_t t_ms, const std::string& message);
    void alarm_cleared(const std::string& code, std::int64_t t_ms);
    void set_state(const std::string& key, const std::string& value, std::int64_t t_ms);
    void job_start(const std::string& name, std::int64_t t_ms);
    /// A job with its record (products, field, ...), replacing a running one.
    void job_start(const JobRecord& record, std::int64_t t_ms);
    void job_stop(std::int64_t t_ms);
    /// The running job's totals from its coverage, as of `t_ms`: from then on they are the
    /// job's area and volume (not the speed x width estimate of the samples).
    void job_coverage(const CoverageTotals& totals, std::int64_t t_ms);
    /// Positions of the running job, in time order (dropped when no job runs).
    void add_positions(const std::vector<PositionRow>& rows);

    WriterStatus status() const;
    /// CPU time the writer thread has used, s (for benchmarks).
    double cpu_seconds() const;
    /// Commits now (not at the next interval) and waits until everything handed in so far is
    /// committed or `timeout_s` passes: an export sees what was recorded before it was asked.
    /// False when the time passed (the disk or the lock holds the rows back).
    bool flush(double timeout_s);

  private:
    struct AlarmUp {
        std::string code, message;
        std::int64_t t_ms;
    };
    struct AlarmDown {
        std::string code;
        std::int64_t t_ms;
    };
    struct StateSet {
        std::string key, value;
        std::int64_t t_ms;
    };
    struct JobStart {
        JobRecord record;
        std::int64_t t_ms;
    };
    struct JobCoverage {
        CoverageTotals totals;
        std::int64_t t_ms;
    };
    struct JobStop {
        std::int64_t t_ms;
    };
    using Op = std::variant<EventRow, AlarmUp, AlarmDown, StateSet, JobStart, JobStop, JobCoverage,
                            PositionRow>;

    struct Agg {
        std::int64_t start = -1;
        double n = 0, p_sum = 0, p_min = 0, p_max = 0, sp_sum = 0, v_sum = 0, v_min = 0, v_max = 0,
               deg_sum = 0, u_sum = 0, u_min = 0, u_max = 0, tr_sum = 0, ar_sum = 0, ar_min = 0,
               ar_max = 0;
        std::int64_t mode = 0, sections = 0;
    };
    struct JobTrack {
        std::int64_t id = 0;
        double base_area = 0, base_volume = 0;
        double ref_area = 0, ref_volume = 0;
        bool have_ref = false;
        double area = 0, volume = 0;
        std::optional<CoverageTotals> coverage;  // once given, the job's totals
    };

    void push(Op op);  // into the inbox
    void run();
    void run_check();
    void lock_database();
    bool commit_batch(bool final);
    void prepare();
    void add_to(Agg& a, const SampleRow& r, std::int64_t period_ms, std::vector<Agg>& closed) const;
    void insert_agg(Stmt& st, const Agg& a);
    void enforce_backlog_limit();

    WriterConfig cfg_;
    Restored restored_;
    Db db_;
    Stmt ins_sample_, ins_1s_, ins_1m_, ins_event_, ins_alarm_, clear_alarm_, ins_state_, ins_job_,
        stop_job_, update_job_, prune_samples_, prune_1s_, prune_1m_, ins_product_, ins_position_,
        job_coverage_;
    void write_job_totals(const JobTrack& j);

    mutable std::mutex m_;
    std::condition_variable cv_, flushed_cv_;
    std::vector<SampleRow> in_samples_;
    std::vector<Op> in_ops_;
    std::uint64_t handed_in_ = 0, committed_upto_ = 0;  // for flush()
    bool running_ = false, stop_ = false;
    bool flush_asked_ = false;  // flush() waits: commit without waiting for the interval
    WriterStatus status_;

    // The writer thread's own.
    std::deque<SampleRow> backlog_;
    std::deque<Op> ops_;
    Agg agg1s_, agg1m_;
    std::optional<JobTrack> job_;
    std::uint64_t batches_ = 0;
    std::thread thread_;

    int lock_fd_ = -1;  // flock(LOCK_EX) on <path>.lock while this writer has the database
    std::thread check_thread_;
    std::atomic<bool> check_stop_{false};
    sqlite3* check_db_ = nullptr;        // the check's connection while it runs (under m_)
    std::optional<std::string> damage_;  // what the check found (under m_)
};

}  // namespace sprayd::history
