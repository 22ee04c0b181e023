#include "units.hpp"

#include <cstdarg>
#include <cstdio>

namespace sprayd::spraytop {

namespace {
constexpr double kPsiPerBar = 14.503773773;
constexpr double kKmhPerMph = 1.609344;
// Litres per hectare in one gallon per acre: 3.785411784 L (US) or 4.54609 L (imperial) per
// 0.40468564224 ha.
constexpr double kLhaPerUsGalAc = 3.785411784 / 0.40468564224;
constexpr double kLhaPerUkGalAc = 4.54609 / 0.40468564224;
constexpr double kHaPerAcre = 0.40468564224;
constexpr double kLitresPerUsGal = 3.785411784, kLitresPerUkGal = 4.54609;
}  // namespace

const char* unit_system_name(UnitSystem system) {
    switch (system) {
        case UnitSystem::metric:
            return "metric";
        case UnitSystem::us:
            return "us";
        case UnitSystem::imperial:
            return "imperial";
    }
    return "metric";
}

std::optional<UnitSystem> parse_unit_system(const std::string& name) {
    for (const UnitSystem s : {UnitSystem::metric, UnitSystem::us, UnitSystem::imperial})
        if (name == unit_system_name(s)) return s;
    return std::nullopt;
}

UnitSystem next_unit_system(UnitSystem system) {
    return system == UnitSystem::metric ? UnitSystem::us
           : system == UnitSystem::us   ? UnitSystem::imperial
                                        : UnitSystem::metric;
}

std::string format(const char* fmt, ...) {
    char buffer[512];
    va_list args;
    va_start(args, fmt);
    const int n = std::vsnprintf(buffer, sizeof buffer, fmt, args);
    va_end(args);
    if (n < 0) return {};
    return std::string(buffer, static_cast<std::size_t>(n) < sizeof buffer
                                   ? static_cast<std::size_t>(n)
                                   : sizeof buffer - 1);
}

const char* Units::pressure_unit() const {
    return system_ == UnitSystem::metric ? "bar" : "psi";
}
double Units::pressure_from_bar(double bar) const {
    return system_ == UnitSystem::metric ? bar : bar * kPsiPerBar;
}
double Units::pressure_to_bar(double shown) const {
    return system_ == UnitSystem::metric ? shown : shown / kPsiPerBar;
}
int Units::pressure_decimals() const {
    return system_ == UnitSystem::metric ? 2 : 1;
}

const char* Units::speed_unit() const {
    return system_ == UnitSystem::metric ? "km/h" : "mph";
}
double Units::speed_from_kmh(double kmh) const {
    return system_ == UnitSystem::metric ? kmh : kmh / kKmhPerMph;
}

const char* Units::rate_unit() const {
    return system_ == UnitSystem::metric ? "L/ha"
           : system_ == UnitSystem::us   ? "US gal/ac"
                                         : "UK gal/ac";
}
double Units::lha_per_unit() const {
    return system_ == UnitSystem::metric ? 1.0
           : system_ == UnitSystem::us   ? kLhaPerUsGalAc
                                         : kLhaPerUkGalAc;
}
double Units::rate_from_lha(double lha) const {
    return lha / lha_per_unit();
}
double Units::rate_to_lha(double shown) const {
    return shown * lha_per_unit();
}
int Units::rate_decimals() const {
    return system_ == UnitSystem::metric ? 0 : 1;
}

std::string Units::pressure_text(double bar) const {
    return format("%.*f %s", pressure_decimals(), pressure_from_bar(bar), pressure_unit());
}
std::string Units::speed_text(double kmh) const {
    return format("%.1f %s", speed_from_kmh(kmh), speed_unit());
}
std::string Units::rate_text(double lha) const {
    return format("%.*f %s", rate_decimals(), rate_from_lha(lha), rate_unit());
}
std::string Units::area_text(double ha) const {
    return system_ == UnitSystem::metric ? format("%.2f ha", ha)
                                         : format("%.2f ac", ha / kHaPerAcre);
}
std::string Units::volume_text(double litres) const {
    return system_ == UnitSystem::metric ? format("%.0f L", litres)
           : system_ == UnitSystem::us   ? format("%.0f US gal", litres / kLitresPerUsGal)
                                         : format("%.0f UK gal", litres / kLitresPerUkGal);
}

}  // namespace sprayd::spraytop
