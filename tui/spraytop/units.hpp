// What the operator reads and types: bar, km/h, L/ha (metric); or psi, mph and gallons per acre,
// US gallons (us) or imperial (UK) gallons (imperial). The wire is always metric (bar, km/h,
// L/ha); conversion happens only here, at the screen's edge.
#pragma once

#include <optional>
#include <string>

namespace sprayd::spraytop {

enum class UnitSystem { metric, us, imperial };

/// "metric", "us", "imperial"; and back (nullopt for another word).
const char* unit_system_name(UnitSystem system);
std::optional<UnitSystem> parse_unit_system(const std::string& name);
/// The next one, for the key that cycles them: metric, us, imperial, metric...
UnitSystem next_unit_system(UnitSystem system);

class Units {
  public:
    explicit Units(UnitSystem system = UnitSystem::metric) : system_(system) {}
    UnitSystem system() const { return system_; }

    const char* pressure_unit() const;
    double pressure_from_bar(double bar) const;
    double pressure_to_bar(double shown) const;
    int pressure_decimals() const;  // bar 2 (0.01 bar), psi 1 (0.1 psi): about the same step

    const char* speed_unit() const;
    double speed_from_kmh(double kmh) const;

    const char* rate_unit() const;
    double rate_from_lha(double lha) const;
    double rate_to_lha(double shown) const;
    int rate_decimals() const;

    /// "3.00 bar", "43.5 psi"
    std::string pressure_text(double bar) const;
    std::string speed_text(double kmh) const;
    std::string rate_text(double lha) const;
    /// What was sprayed: "1.23 ha", "3.05 ac"; "245 L", "65 US gal", "54 UK gal"
    std::string area_text(double ha) const;
    std::string volume_text(double litres) const;

  private:
    double lha_per_unit() const;
    UnitSystem system_;
};

/// printf-style formatting into a std::string.
std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace sprayd::spraytop
