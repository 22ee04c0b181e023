#include "record/isoxml_bin.hpp"

#include <chrono>
#include <ctime>
#include <stdexcept>

namespace sprayd::record::isoxml {

namespace {
template <typename T>
void put_le(std::string& bin, T v) {
    using U = std::make_unsigned_t<T>;
    auto u = static_cast<U>(v);
    for (std::size_t i = 0; i < sizeof(T); ++i) {
        bin.push_back(static_cast<char>(u & 0xFFu));
        u = static_cast<U>(u >> 8);
    }
}
}  // namespace

LocalStamp local_stamp(std::int64_t unix_ms) {
    std::int64_t s = unix_ms / 1000, ms = unix_ms % 1000;
    if (ms < 0) {
        ms += 1000;
        --s;
    }
    const auto t = static_cast<std::time_t>(s);
    std::tm tm{};
    if (::localtime_r(&t, &tm) == nullptr)
        throw std::runtime_error("a position's time cannot be put in local time");
    using namespace std::chrono;
    const year_month_day date{year{tm.tm_year + 1900}, month{static_cast<unsigned>(tm.tm_mon + 1)},
                              day{static_cast<unsigned>(tm.tm_mday)}};
    const auto days = (sys_days{date} - sys_days{year{1980} / January / 1}).count();
    if (days < 0 || days > 0xFFFF)
        throw std::runtime_error(
            "a position's date is outside what a time log holds "
            "(1980-01-01 to 2159)");
    LocalStamp out;
    out.ms_of_day =
        static_cast<std::uint32_t>(((tm.tm_hour * 60 + tm.tm_min) * 60 + tm.tm_sec) * 1000 + ms);
    out.days_since_1980 = static_cast<std::uint16_t>(days);
    return out;
}

void append_record(std::string& bin, const PositionSlots& slots, const TlgRecord& r) {
    put_le(bin, r.time.ms_of_day);
    put_le(bin, r.time.days_since_1980);
    put_le(bin, r.position.north_1e7deg);
    put_le(bin, r.position.east_1e7deg);
    if (slots.up) put_le(bin, r.position.up_mm);
    if (slots.status) put_le(bin, r.position.status);
    if (slots.hdop) put_le(bin, r.position.hdop_0_1);
    if (slots.satellites) put_le(bin, r.position.satellites);
    if (r.values.size() > 255) throw std::logic_error("a time log record holds at most 255 values");
    put_le(bin, static_cast<std::uint8_t>(r.values.size()));
    for (const auto& [index, value] : r.values) {
        put_le(bin, index);
        put_le(bin, value);
    }
}

}  // namespace sprayd::record::isoxml
