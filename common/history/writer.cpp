#include "history/writer.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>

#include "history/schema.hpp"
#include "units/round.hpp"

namespace sprayd::history {

namespace {
using units::round_to;
constexpr std::int64_t kDayMs = 86400000;
}  // namespace

Writer::Writer(WriterConfig c) : cfg_(std::move(c)) {
    status_.path = cfg_.path;
}

Writer::~Writer() {
    stop();
    if (lock_fd_ >= 0) ::close(lock_fd_);  // lets the next sprayd have the database
}

namespace {
// "pid 1234 (sprayd)" from the lock file the holder wrote, or "" when it cannot be told.
std::string lock_holder(const std::string& lock_path) {
    std::ifstream in(lock_path);
    long pid = 0;
    if (!(in >> pid) || pid <= 0) return "";
    std::string out = "pid " + std::to_string(pid);
    std::ifstream comm("/proc/" + std::to_string(pid) + "/comm");
    std::string name;
    if (std::getline(comm, name) && !name.empty()) out += " (" + name + ")";
    return out;
}
}  // namespace

void Writer::lock_database() {
    if (lock_fd_ >= 0) return;
    // flock, not SQLite's own fcntl locks: it holds for the writer's lifetime (not one
    // transaction), between two writers of one process too, and goes with the process.
    const std::string lock_path = cfg_.path + ".lock";
    const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0)
        throw DbError(SQLITE_CANTOPEN,
                      "cannot open the lock file " + lock_path + ": " + std::strerror(errno));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
        const int err = errno;
        ::close(fd);
        if (err != EWOULDBLOCK)
            throw DbError(SQLITE_CANTOPEN, "cannot lock " + lock_path + ": " + std::strerror(err));
        const std::string holder = lock_holder(lock_path);
        throw DbError(SQLITE_BUSY, cfg_.path + " is in use by another sprayd" +
                                       (holder.empty() ? "" : " (" + holder + ")") +
                                       ": two daemons must not write one history; stop the "
                                       "other one, or give this one a database of its own");
    }
    // Who holds it, for the message above; the lock itself is what counts.
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd, 0) != 0 ||
        ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
        // Not fatal: only the other process's message loses the pid.
    }
    lock_fd_ = fd;
}

void Writer::open() {
    try {
        if (const auto why = database_path_problem(cfg_.path)) throw DbError(SQLITE_CANTOPEN, *why);
        lock_database();
        Opened o = open_for_writing(cfg_.path, cfg_.busy_timeout_ms);
        db_ = std::move(o.db);
        status_.set_aside_as = o.set_aside_as;
        prepare();
        // What the last run left.
        {
            Stmt st(db_, "SELECT key, value FROM state");
            while (st.step())
                restored_.state[std::string(st.text(0))] = std::string(st.text(1));
        }
        {
            Stmt st(db_, "SELECT max(t_ms) FROM samples");
            if (st.step() && st.type(0) != SQLITE_NULL) restored_.last_sample_ms = st.int64(0);
        }
        {
            Stmt st(db_,
                    "SELECT id, name, started_ms, area_ha, volume_l FROM jobs WHERE stopped_ms IS "
                    "NULL ORDER BY id DESC LIMIT 1");
            if (st.step()) {
                restored_.open_job = Restored::Job{st.int64(0), std::string(st.text(1)),
                                                   st.int64(2), st.real(3), st.real(4)};
                JobTrack j;
                j.id = st.int64(0);
                j.base_area = j.area = st.real(3);
                j.base_volume = j.volume = st.real(4);
                job_ = j;
            }
        }
        // Alarms still open when the last run ended were cleared by its end.
        if (restored_.last_sample_ms) {
            Stmt st(db_,
                    "UPDATE alarms SET cleared_ms = max(raised_ms, ?1), cleared_by = 'shutdown' "
                    "WHERE cleared_ms IS NULL");
            st.bind(1, *restored_.last_sample_ms).run();
        }
        std::lock_guard lk(m_);
        status_.open = true;
        status_.ok = true;
        status_.problem.clear();
    } catch (const std::exception& e) {
        db_.close();
        if (lock_fd_ >= 0) ::close(lock_fd_);
        lock_fd_ = -1;
        std::lock_guard lk(m_);
        status_.open = false;
        status_.ok = false;
        status_.problem = e.what();
    }
}

void Writer::write_job_totals(const JobTrack& j) {
    if (!j.coverage) return;
    job_coverage_.bind(1, j.id)
        .bind(2, round_to(j.coverage->area_ha, 1e-6))
        .bind(3, round_to(j.coverage->volume_l, 1e-4))
        .bind(4, round_to(j.coverage->overlap_ha, 1e-6))
        .bind(5, round_to(j.coverage->gaps_ha, 1e-6))
        .run();
}

void Writer::prepare() {
    ins_sample_ = Stmt(db_,
                       "INSERT OR IGNORE INTO samples VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, "
                       "?10)");
    const char* agg_values =
        " VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, "
        "?19)";
    ins_1s_ = Stmt(db_, std::string("INSERT OR REPLACE INTO samples_1s") + agg_values);
    ins_1m_ = Stmt(db_, std::string("INSERT OR REPLACE INTO samples_1m") + agg_values);
    ins_event_ = Stmt(db_,
                      "INSERT INTO events (t_ms, kind, actor, old, new, note) VALUES (?1, ?2, ?3, "
                      "?4, ?5, ?6)");
    ins_alarm_ = Stmt(db_, "INSERT INTO alarms (code, raised_ms, message) VALUES (?1, ?2, ?3)");
    clear_alarm_ = Stmt(db_,
                        "UPDATE alarms SET cleared_ms = ?2, cleared_by = 'condition' WHERE code = "
                        "?1 AND cleared_ms IS NULL");
    ins_state_ = Stmt(db_, "INSERT OR REPLACE INTO state VALUES (?1, ?2, ?3)");
    ins_job_ = Stmt(db_,
                    "INSERT INTO jobs (name, started_ms, field, crop, operator, water_lha, note, "
                    "boom) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)");
    ins_product_ = Stmt(db_, "INSERT INTO job_products VALUES (?1, ?2, ?3, ?4)");
    ins_position_ = Stmt(db_,
                         "INSERT OR IGNORE INTO positions VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, "
                         "?9, ?10, ?11, ?12, ?13)");
    job_coverage_ = Stmt(db_,
                         "UPDATE jobs SET area_ha = ?2, volume_l = ?3, overlap_ha = ?4, gaps_ha "
                         "= ?5 WHERE id = ?1");
    stop_job_ =
        Stmt(db_, "UPDATE jobs SET stopped_ms = ?2, area_ha = ?3, volume_l = ?4 WHERE id = ?1");
    update_job_ = Stmt(db_, "UPDATE jobs SET area_ha = ?2, volume_l = ?3 WHERE id = ?1");
    // Oldest first, a few at a time: each step is short whatever the backlog of old rows.
    prune_samples_ = Stmt(db_,
                          "DELETE FROM samples WHERE t_ms IN (SELECT t_ms FROM samples WHERE t_ms "
                          "< ?1 ORDER BY t_ms LIMIT ?2)");
    prune_1s_ = Stmt(db_,
                     "DELETE FROM samples_1s WHERE t_ms IN (SELECT t_ms FROM samples_1s WHERE t_ms "
                     "< ?1 ORDER BY t_ms LIMIT ?2)");
    prune_1m_ = Stmt(db_,
                     "DELETE FROM samples_1m WHERE t_ms IN (SELECT t_ms FROM samples_1m WHERE t_ms "
                     "< ?1 ORDER BY t_ms LIMIT ?2)");
}

void Writer::start() {
    std::lock_guard lk(m_);
    if (running_) return;
    running_ = true;
    stop_ = false;
    thread_ = std::thread([this] { run(); });
    if (db_) {
        check_stop_ = false;
        status_.check = "running";
        check_thread_ = std::thread([this] { run_check(); });
    }
}

void Writer::stop() {
    {
        std::lock_guard lk(m_);
        if (!running_) return;
        stop_ = true;
    }
    check_stop_ = true;
    {
        // PRAGMA quick_check is one long step: only an interrupt ends it early.
        std::lock_guard lk(m_);
        if (check_db_ != nullptr) sqlite3_interrupt(check_db_);
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
    if (check_thread_.joinable()) check_thread_.join();
    std::lock_guard lk(m_);
    running_ = false;
}

void Writer::run_check() {
    // Last in line for the CPU: the check may take half a minute on a large file, and the
    // daemon's io thread must not wait behind it.
    ::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), 19);
    std::string state = "ok", found;
    try {
        Db db(cfg_.path, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX);
        // stop() may interrupt the connection while it is here, and only then.
        struct Registered {
            Writer& w;
            Registered(Writer& writer, sqlite3* c) : w(writer) {
                std::lock_guard lk(w.m_);
                w.check_db_ = c;
            }
            ~Registered() {
                std::lock_guard lk(w.m_);
                w.check_db_ = nullptr;
            }
            Registered(const Registered&) = delete;
            Registered& operator=(const Registered&) = delete;
        } registered(*this, db.get());
        // A stop that comes before the check's long step is caught here, one during it by
        // sqlite3_interrupt in stop().
        sqlite3_progress_handler(
            db.get(), 1,
            [](void* stop) -> int { return static_cast<std::atomic<bool>*>(stop)->load() ? 1 : 0; },
            &check_stop_);
        found = quick_check(db);
        if (found != "ok") state = "damaged";
    } catch (const DbError& e) {
        const bool corrupt = e.primary() == SQLITE_CORRUPT || e.primary() == SQLITE_NOTADB;
        state = corrupt && !check_stop_ ? "damaged" : "stopped";
        found = e.what();
    }
    std::lock_guard lk(m_);
    status_.check = state;
    if (state != "damaged") return;
    std::ofstream(damage_marker(cfg_.path)) << found << "\n";
    damage_ = "PRAGMA quick_check found damage in " + cfg_.path + " (" + found +
              "); sprayd goes on writing to it and sets it aside at the next start";
}

void Writer::add_samples(const std::vector<SampleRow>& rows) {
    if (rows.empty()) return;
    std::lock_guard lk(m_);
    in_samples_.insert(in_samples_.end(), rows.begin(), rows.end());
    handed_in_ += rows.size();
    // The inbox itself is bounded too: a writer stuck in SQLite for long must not make the
    // daemon grow.
    if (in_samples_.size() > cfg_.max_backlog_rows) {
        const std::size_t extra = in_samples_.size() - cfg_.max_backlog_rows;
        in_samples_.erase(in_samples_.begin(),
                          in_samples_.begin() + static_cast<std::ptrdiff_t>(extra));
        status_.rows_dropped += extra;
    }
}

void Writer::push(Op op) {
    std::lock_guard lk(m_);
    in_ops_.push_back(std::move(op));
    ++handed_in_;
}

void Writer::add_event(EventRow e) {
    push(std::move(e));
}

void Writer::alarm_raised(const std::string& code, std::int64_t t_ms, const std::string& message) {
    push(AlarmUp{code, message, t_ms});
}

void Writer::alarm_cleared(const std::string& code, std::int64_t t_ms) {
    push(AlarmDown{code, t_ms});
}

void Writer::set_state(const std::string& key, const std::string& value, std::int64_t t_ms) {
    push(StateSet{key, value, t_ms});
}

void Writer::job_start(const std::string& name, std::int64_t t_ms) {
    JobRecord r;
    r.name = name;
    push(JobStart{std::move(r), t_ms});
}

void Writer::job_start(const JobRecord& record, std::int64_t t_ms) {
    push(JobStart{record, t_ms});
}

void Writer::job_coverage(const CoverageTotals& totals, std::int64_t t_ms) {
    push(JobCoverage{totals, t_ms});
}

void Writer::add_positions(const std::vector<PositionRow>& rows) {
    for (const auto& r : rows)
        push(r);
}

void Writer::job_stop(std::int64_t t_ms) {
    push(JobStop{t_ms});
}

WriterStatus Writer::status() const {
    std::lock_guard lk(m_);
    WriterStatus s = status_;
    if (damage_) {  // whatever the commits do, the file is not sound
        s.ok = false;
        s.problem = *damage_ + (s.problem.empty() ? "" : "; " + s.problem);
    }
    return s;
}

double Writer::cpu_seconds() const {
    if (!thread_.joinable()) return 0.0;
    clockid_t cid;
    if (pthread_getcpuclockid(const_cast<std::thread&>(thread_).native_handle(), &cid) != 0)
        return 0.0;
    timespec ts{};
    clock_gettime(cid, &ts);
    return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

bool Writer::flush(double timeout_s) {
    std::unique_lock lk(m_);
    const std::uint64_t target = handed_in_;
    if (committed_upto_ >= target) return true;
    flush_asked_ = true;
    cv_.notify_all();
    return flushed_cv_.wait_for(lk, std::chrono::duration<double>(timeout_s),
                                [&] { return committed_upto_ >= target; });
}

void Writer::run() {
    const auto interval = std::chrono::duration<double>(cfg_.commit_interval_s);
    auto next = std::chrono::steady_clock::now() + interval;
    for (;;) {
        bool final = false;
        {
            std::unique_lock lk(m_);
            cv_.wait_until(lk, next, [&] { return stop_ || flush_asked_; });
            final = stop_;
            flush_asked_ = false;
        }
        commit_batch(final);
        if (final) break;
        // A commit flush() asked for before its time leaves the interval's own where it was.
        const auto now = std::chrono::steady_clock::now();
        if (next > now) continue;
        next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(interval);
        if (next < now) next = now;
    }
}

void Writer::enforce_backlog_limit() {
    if (backlog_.size() > cfg_.max_backlog_rows) {
        const std::size_t extra = backlog_.size() - cfg_.max_backlog_rows;
        backlog_.erase(backlog_.begin(), backlog_.begin() + static_cast<std::ptrdiff_t>(extra));
        std::lock_guard lk(m_);
        status_.rows_dropped += extra;
    }
    // Events are few; keep the newest 100000 of them whatever happens.
    while (ops_.size() > 100000) {
        ops_.pop_front();
        std::lock_guard lk(m_);
        ++status_.rows_dropped;
    }
}

void Writer::add_to(Agg& a, const SampleRow& r, std::int64_t period_ms,
                    std::vector<Agg>& closed) const {
    const std::int64_t start = r.t_ms - ((r.t_ms % period_ms) + period_ms) % period_ms;
    if (a.n > 0 && start != a.start) {
        closed.push_back(a);
        a = Agg{};
    }
    if (a.n == 0) {
        a.start = start;
        a.p_min = a.p_max = r.pressure_bar;
        a.v_min = a.v_max = r.speed_kmh;
        a.u_min = a.u_max = r.voltage_v;
        a.ar_min = a.ar_max = r.actual_rate_lha;
    }
    a.n += 1;
    a.p_sum += r.pressure_bar;
    a.p_min = std::min(a.p_min, r.pressure_bar);
    a.p_max = std::max(a.p_max, r.pressure_bar);
    a.sp_sum += r.setpoint_bar;
    a.v_sum += r.speed_kmh;
    a.v_min = std::min(a.v_min, r.speed_kmh);
    a.v_max = std::max(a.v_max, r.speed_kmh);
    a.deg_sum += r.valve_deg;
    a.u_sum += r.voltage_v;
    a.u_min = std::min(a.u_min, r.voltage_v);
    a.u_max = std::max(a.u_max, r.voltage_v);
    a.tr_sum += r.target_rate_lha;
    a.ar_sum += r.actual_rate_lha;
    a.ar_min = std::min(a.ar_min, r.actual_rate_lha);
    a.ar_max = std::max(a.ar_max, r.actual_rate_lha);
    a.mode = r.mode;
    a.sections = r.sections;
}

void Writer::insert_agg(Stmt& st, const Agg& a) {
    const double n = a.n;
    st.bind(1, a.start)
        .bind(2, static_cast<std::int64_t>(n))
        .bind(3, round_to(a.p_sum / n, 1e-4))
        .bind(4, a.p_min)
        .bind(5, a.p_max)
        .bind(6, round_to(a.sp_sum / n, 1e-4))
        .bind(7, round_to(a.v_sum / n, 1e-3))
        .bind(8, a.v_min)
        .bind(9, a.v_max)
        .bind(10, round_to(a.deg_sum / n, 1e-4))
        .bind(11, round_to(a.u_sum / n, 1e-3))
        .bind(12, a.u_min)
        .bind(13, a.u_max)
        .bind(14, round_to(a.tr_sum / n, 0.1))
        .bind(15, round_to(a.ar_sum / n, 0.1))
        .bind(16, a.ar_min)
        .bind(17, a.ar_max)
        .bind(18, a.mode)
        .bind(19, a.sections)
        .run();
}

bool Writer::commit_batch(bool final) {
    std::uint64_t upto = 0;
    {
        std::lock_guard lk(m_);
        for (auto& s : in_samples_)
            backlog_.push_back(s);
        in_samples_.clear();
        for (auto& o : in_ops_)
            ops_.push_back(std::move(o));
        in_ops_.clear();
        upto = handed_in_;
    }
    enforce_backlog_limit();
    if (!db_) {
        // No database at all: nothing is kept; say how much is lost.
        std::lock_guard lk(m_);
        status_.rows_dropped += backlog_.size();
        backlog_.clear();
        ops_.clear();
        committed_upto_ = upto;
        flushed_cv_.notify_all();
        return false;
    }
    if (backlog_.empty() && ops_.empty() && !final) {
        std::lock_guard lk(m_);
        committed_upto_ = upto;
        flushed_cv_.notify_all();
        return true;
    }
    // The aggregates and the job advance only when the batch commits: work on copies.
    Agg a1 = agg1s_, a60 = agg1m_;
    std::optional<JobTrack> job = job_;
    std::size_t samples_done = 0, samples_ignored = 0;
    try {
        db_.exec("BEGIN IMMEDIATE");
        std::vector<Agg> closed1, closed60;
        auto apply_sample = [&](const SampleRow& r) {
            // A sample whose time is already stored (a second writer, a clock set back) is
            // ignored by the table: it counts as dropped, not written.
            const int stored = ins_sample_.bind(1, r.t_ms)
                                   .bind(2, round_to(r.pressure_bar, 1e-4))
                                   .bind(3, round_to(r.setpoint_bar, 1e-4))
                                   .bind(4, round_to(r.speed_kmh, 1e-3))
                                   .bind(5, round_to(r.valve_deg, 1e-4))
                                   .bind(6, round_to(r.voltage_v, 1e-3))
                                   .bind(7, r.mode)
                                   .bind(8, static_cast<std::int64_t>(r.sections))
                                   .bind(9, round_to(r.target_rate_lha, 0.1))
                                   .bind(10, round_to(r.actual_rate_lha, 0.1))
                                   .run();
            if (stored == 0) {
                ++samples_ignored;
            } else {
                ++samples_done;
                add_to(a1, r, 1000, closed1);
                add_to(a60, r, 60000, closed60);
            }
            // The totals are the daemon's own, whatever the table kept.
            if (job && !job->coverage) {
                if (!job->have_ref) {
                    job->ref_area = r.area_ha_total;
                    job->ref_volume = r.volume_l_total;
                    job->have_ref = true;
                }
                job->area = job->base_area + (r.area_ha_total - job->ref_area);
                job->volume = job->base_volume + (r.volume_l_total - job->ref_volume);
            }
        };
        auto apply_op = [&](const Op& op) {
            if (const auto* e = std::get_if<EventRow>(&op)) {
                ins_event_.bind(1, e->t_ms)
                    .bind(2, e->kind)
                    .bind(3, e->actor)
                    .bind_or_null(4, e->old_value)
                    .bind_or_null(5, e->new_value)
                    .bind_or_null(6, e->note)
                    .run();
            } else if (const auto* u = std::get_if<AlarmUp>(&op)) {
                ins_alarm_.bind(1, u->code).bind(2, u->t_ms).bind(3, u->message).run();
            } else if (const auto* d = std::get_if<AlarmDown>(&op)) {
                clear_alarm_.bind(1, d->code).bind(2, d->t_ms).run();
            } else if (const auto* s = std::get_if<StateSet>(&op)) {
                ins_state_.bind(1, s->key).bind(2, s->value).bind(3, s->t_ms).run();
            } else if (const auto* js = std::get_if<JobStart>(&op)) {
                if (job) {
                    write_job_totals(*job);
                    stop_job_.bind(1, job->id)
                        .bind(2, js->t_ms)
                        .bind(3, job->area)
                        .bind(4, job->volume)
                        .run();
                }
                const JobRecord& rec = js->record;
                ins_job_.bind(1, rec.name)
                    .bind(2, js->t_ms)
                    .bind_or_null(3, rec.field)
                    .bind_or_null(4, rec.crop)
                    .bind_or_null(5, rec.operator_name)
                    .bind_real_or_null(6, rec.water_lha)
                    .bind_or_null(7, rec.note)
                    .bind_or_null(8, rec.boom)
                    .run();
                JobTrack j;
                j.id = sqlite3_last_insert_rowid(db_.get());
                for (const auto& p : rec.products)
                    ins_product_.bind(1, j.id).bind(2, p.name).bind(3, p.dose).bind(4, p.unit).run();
                job = j;
            } else if (const auto* je = std::get_if<JobStop>(&op)) {
                if (job) {
                    write_job_totals(*job);
                    stop_job_.bind(1, job->id)
                        .bind(2, je->t_ms)
                        .bind(3, round_to(job->area, 1e-6))
                        .bind(4, round_to(job->volume, 1e-4))
                        .run();
                }
                job.reset();
            } else if (const auto* jc = std::get_if<JobCoverage>(&op)) {
                if (job) {
                    job->coverage = jc->totals;
                    job->area = jc->totals.area_ha;
                    job->volume = jc->totals.volume_l;
                }
            } else if (const auto* pr = std::get_if<PositionRow>(&op)) {
                if (job)
                    ins_position_.bind(1, pr->t_ms)
                        .bind(2, job->id)
                        .bind(3, pr->fix)
                        .bind_real_or_null(4, pr->lat_deg)
                        .bind_real_or_null(5, pr->lon_deg)
                        .bind_real_or_null(6, pr->alt_m)
                        .bind_real_or_null(7, pr->track_deg)
                        .bind_real_or_null(8, pr->speed_kmh)
                        .bind_real_or_null(9, pr->hdop)
                        .bind_int_or_null(10, pr->satellites)
                        .bind(11, static_cast<std::int64_t>(pr->sections))
                        .bind(12, round_to(pr->target_rate_lha, 0.1))
                        .bind(13, round_to(pr->actual_rate_lha, 0.1))
                        .run();
            }
        };
        // In time order: a job started before these samples counts them, one stopped before
        // them does not.
        auto op_time = [](const Op& op) {
            return std::visit([](const auto& o) { return o.t_ms; }, op);
        };
        auto next = backlog_.begin();
        for (const auto& op : ops_) {
            for (; next != backlog_.end() && next->t_ms < op_time(op); ++next)
                apply_sample(*next);
            apply_op(op);
        }
        for (; next != backlog_.end(); ++next)
            apply_sample(*next);
        if (final) {  // the last partial intervals too
            if (a1.n > 0) closed1.push_back(a1);
            if (a60.n > 0) closed60.push_back(a60);
            a1 = Agg{};
            a60 = Agg{};
        }
        for (const auto& a : closed1)
            insert_agg(ins_1s_, a);
        for (const auto& a : closed60)
            insert_agg(ins_1m_, a);
        if (job) {
            update_job_.bind(1, job->id)
                .bind(2, round_to(job->area, 1e-6))
                .bind(3, round_to(job->volume, 1e-4))
                .run();
            write_job_totals(*job);
        }
        // Retention: a small step every ten batches.
        if (++batches_ % 10 == 0 && !backlog_.empty()) {
            const std::int64_t now = backlog_.back().t_ms;
            auto prune = [&](Stmt& st, double days) {
                st.bind(1, now - static_cast<std::int64_t>(days * kDayMs))
                    .bind(2, cfg_.prune_batch)
                    .run();
            };
            prune(prune_samples_, cfg_.samples_days);
            prune(prune_1s_, cfg_.seconds_days);
            prune(prune_1m_, cfg_.minutes_days);
        }
        db_.exec("COMMIT");
    } catch (const DbError& e) {
        sqlite3_exec(db_.get(), "ROLLBACK", nullptr, nullptr, nullptr);
        std::lock_guard lk(m_);
        status_.ok = false;
        status_.problem = e.what();
        ++status_.failures;
        status_.backlog = backlog_.size();
        if (final) status_.rows_dropped += backlog_.size();
        return false;
    }
    agg1s_ = a1;
    agg1m_ = a60;
    job_ = job;
    backlog_.clear();
    ops_.clear();
    std::lock_guard lk(m_);
    status_.ok = true;
    status_.problem.clear();
    status_.rows_written += samples_done;
    status_.rows_dropped += samples_ignored;
    ++status_.commits;
    status_.backlog = 0;
    committed_upto_ = upto;
    flushed_cv_.notify_all();
    return true;
}

}  // namespace sprayd::history
