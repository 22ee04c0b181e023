#include "app.hpp"

#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "client.hpp"
#include "input.hpp"
#include "model.hpp"
#include "screen.hpp"
#include "terminal.hpp"

namespace sprayd::spraytop {

using nlohmann::json;

namespace {

constexpr double kRedraw_s = 0.2;        // 5 frames a second: steady, and cheap
constexpr double kRetry_s = 1.0;         // while the daemon is away
constexpr double kStatusEvery_s = 1.0;   // the fields samples do not carry
constexpr double kHistoryEvery_s = 5.0;  // the 10 min plot, while it is shown
constexpr double kWatchHz = 10.0;        // 0.1 s a point: the 10 s span still looks smooth
constexpr double kBannerWait_s = 2.0;
constexpr double kJobMapEvery_s = 1.0;   // the field view's coverage map, while it is shown

volatile std::sig_atomic_t stop_signal = 0;
extern "C" void on_stop_signal(int signal) {
    stop_signal = signal;
}

Now clock_now() {
    using namespace std::chrono;
    return {duration<double>(steady_clock::now().time_since_epoch()).count(),
            duration<double>(system_clock::now().time_since_epoch()).count()};
}

class Session {
  public:
    Session(const Options& options, Terminal& terminal)
        : terminal_(terminal),
          path_(options.socket.empty() ? tui::default_socket() : options.socket) {
        model_.socket_path = path_;
        ui_.units = Units(options.units);
        ui_.ascii = !terminal_.unicode();
    }

    int run() {
        double last_draw = -1e9;
        bool draw_now = true;
        while (!ui_.quit && stop_signal == 0) {
            Now now = clock_now();
            if (!client_ && now.monotonic_s >= next_connect_s_) connect(now);
            if (client_) ask(now);
            if (client_) ask_job_map(now);
            if (model_.new_alarm) {
                terminal_.beep();
                model_.new_alarm = false;
            }
            if (draw_now || now.monotonic_s - last_draw >= kRedraw_s) {
                model_.now = now;
                model_.clock = clock_with_zone_text(now.epoch_s);
                terminal_.draw(render(model_, ui_, terminal_.width(), terminal_.height()));
                last_draw = now.monotonic_s;
                draw_now = false;
            }

            pollfd fds[2] = {{STDIN_FILENO, POLLIN, 0}, {client_ ? client_->fd() : -1, POLLIN, 0}};
            double wait_s = last_draw + kRedraw_s - now.monotonic_s;
            if (!client_) wait_s = std::min(wait_s, next_connect_s_ - now.monotonic_s);
            const int wait_ms = std::max(0, static_cast<int>(wait_s * 1000.0) + 1);
            const int ready = ::poll(fds, client_ ? 2 : 1, wait_ms);
            if (ready < 0 && errno != EINTR) return 1;
            if (ready > 0 && (fds[0].revents & (POLLHUP | POLLERR | POLLNVAL)) != 0)
                return 0;  // the terminal went away

            now = clock_now();
            const Terminal::Input input = terminal_.read();  // also after EINTR: SIGWINCH
            if (input.resized) draw_now = true;
            for (const int k : input.keys) {
                if (k == key::redraw) terminal_.repaint();
                for (const auto& request : handle_key(ui_, model_, k, now))
                    send_write(request, now);
                draw_now = true;
            }
            if (client_ && ready > 0 && (fds[1].revents & (POLLIN | POLLHUP | POLLERR)) != 0)
                receive(now);
        }
        return 0;
    }

  private:
    void connect(const Now& now) {
        try {
            client_ = std::make_unique<tui::Client>(path_, kBannerWait_s);
            const json& banner = client_->banner();
            if (banner.value("proto_major", 0) != 1)
                throw tui::ConnectError(
                    "sprayd at " + path_ + " speaks protocol " +
                    std::to_string(banner.value("proto_major", 0)) +
                    "; this spraytop speaks protocol 1: use the spraytop that came with it");
            on_connected(model_, banner, now);
            send_read({{"class", "watch"}, {"hz", kWatchHz}}, now);
            send_read({{"class", "status"}}, now);
            next_status_s_ = now.monotonic_s + kStatusEvery_s;
            // Fine enough that the 10 s and 60 s plots start full, not only the 10 min one.
            send_read({{"class", "history"}, {"span_s", 600}, {"points", 2000}, {"events", 20}},
                      now);
            next_history_s_ = now.monotonic_s + kHistoryEvery_s;
        } catch (const tui::ConnectError& e) {
            lose(e.what(), now);
        }
    }

    int history_points() const {
        return std::clamp(plot_points_across(terminal_.width()), 10, 2000);
    }

    void ask(const Now& now) {
        if (now.monotonic_s >= next_status_s_) {
            next_status_s_ = now.monotonic_s + kStatusEvery_s;
            send_read({{"class", "status"}}, now);
        }
        if (client_ && ui_.span == Span::ten_minutes &&
            model_.history_state == HistoryState::available && now.monotonic_s >= next_history_s_) {
            next_history_s_ = now.monotonic_s + kHistoryEvery_s;
            send_read({{"class", "history"},
                       {"span_s", 600},
                       {"points", history_points()},
                       {"events", 0}},
                      now);
        }
    }

    void ask_job_map(const Now& now) {
        if (!ui_.field || now.monotonic_s < next_map_s_) return;
        next_map_s_ = now.monotonic_s + kJobMapEvery_s;
        send_read({{"class", "job_map"}}, now);
    }

    void send_read(const json& request, const Now& now) {
        if (!client_) return;
        try {
            reads_[client_->send_request(request)] = request.value("class", "");
        } catch (const tui::ConnectError& e) {
            lose(e.what(), now);
        }
    }

    void send_write(const json& request, const Now& now) {
        if (!client_) {
            handle_not_sent(
                ui_, request,
                "not connected to sprayd (" + model_.link_error + "); spraytop keeps trying",
                now.monotonic_s);
            return;
        }
        try {
            writes_[client_->send_request(request)] = request;
        } catch (const tui::ConnectError& e) {
            handle_not_sent(ui_, request, e.what(), now.monotonic_s);
            lose(e.what(), now);
        }
    }

    void receive(const Now& now) {
        try {
            while (client_) {
                auto message = client_->next_message(0.0);
                if (!message) break;
                dispatch(*message, now);
            }
        } catch (const tui::ConnectError& e) {
            lose(e.what(), now);
        }
    }

    void dispatch(const json& message, const Now& now) {
        const auto id = message.find("id");
        if (id == message.end() || !id->is_number_integer()) {
            apply_message(model_, message, now);
            return;
        }
        model_.last_message_s = now.monotonic_s;
        const long n = id->get<long>();
        if (const auto w = writes_.find(n); w != writes_.end()) {
            handle_reply(ui_, model_, w->second, message, now);
            writes_.erase(w);
            return;
        }
        const auto r = reads_.find(n);
        if (r == reads_.end()) return;
        const std::string asked = r->second;
        reads_.erase(r);
        const bool error = message.value("class", "") == "error";
        if (asked == "history")
            apply_history(model_, message, now);  // an error says there is no history yet
        else if (!error)
            apply_message(model_, message, now);
        else
            say(ui_, Tone::error, asked + " refused: " + message.value("message", ""),
                now.monotonic_s);
    }

    void lose(const std::string& why, const Now& now) {
        client_.reset();
        on_connection_failed(model_, why, now);
        for (const auto& [id, request] : writes_)
            handle_not_sent(ui_, request,
                            "the connection was lost before sprayd answered; check whether it "
                            "was applied",
                            now.monotonic_s);
        writes_.clear();
        reads_.clear();
        next_connect_s_ = now.monotonic_s + kRetry_s;
    }

    Terminal& terminal_;
    std::string path_;
    Model model_;
    Ui ui_;
    std::unique_ptr<tui::Client> client_;
    std::map<long, json> writes_;        // sent, waiting for the reply
    std::map<long, std::string> reads_;  // status, watch, history: their class
    double next_connect_s_ = 0.0, next_status_s_ = 0.0, next_history_s_ = 0.0;
    double next_map_s_ = 0.0;
};

}  // namespace

int run(const Options& options) {
    Terminal terminal(options.monochrome);
    struct sigaction action {};
    action.sa_handler = on_stop_signal;
    sigemptyset(&action.sa_mask);
    for (const int s : {SIGINT, SIGTERM, SIGHUP})
        sigaction(s, &action, nullptr);
    Session session(options, terminal);
    return session.run();
}

}  // namespace sprayd::spraytop
