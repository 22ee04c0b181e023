// The J1939 speed decoders and the sprayer's own frames (common/can): any identifier, any DLC,
// any data. Decoded speeds stay in the field's range, and what is decoded encodes back to the
// same message.
#include <linux/can.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "can/j1939.hpp"
#include "can/plant_frames.hpp"

namespace j = sprayd::can::j1939;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 5) return 0;
    can_frame f{};
    std::memcpy(&f.can_id, data, 4);
    f.can_dlc = data[4];  // any value: a driver must not be trusted to keep it at 8 or less
    std::memcpy(f.data, data + 5, std::min<std::size_t>(size - 5, sizeof f.data));

    const std::uint32_t id29 = f.can_id & CAN_EFF_MASK;
    if (j::compose_id(j::parse_id(id29)) != id29) std::abort();

    if (const auto m = j::decode_speed_distance(f)) {
        if (m->speed_validity == j::Validity::valid &&
            !(m->speed_mps >= 0.0 && m->speed_mps <= 0xFAFF * 0.001))
            std::abort();
        if (m->distance_valid && !(m->distance_m >= 0.0 && m->distance_m <= 0xFAFFFFFFu * 0.001))
            std::abort();
        if (const auto v = j::forward_speed_kmh(*m); v && !std::isfinite(*v)) std::abort();
        const auto back = j::decode_speed_distance(j::encode_speed_distance(*m));
        if (!back || back->pgn != m->pgn || back->source_address != m->source_address ||
            back->speed_validity != m->speed_validity || back->speed_mps != m->speed_mps)
            std::abort();
        if (f.can_dlc >= 8 &&
            (back->direction != m->direction || back->speed_source != m->speed_source))
            std::abort();
    }
    if (const auto c = j::decode_ccvs(f)) {
        if (c->speed_validity == j::Validity::valid &&
            !(c->speed_kmh >= 0.0 && c->speed_kmh <= 0xFAFF / 256.0))
            std::abort();
        const auto back = j::decode_ccvs(j::encode_ccvs(*c));
        if (!back || back->speed_validity != c->speed_validity || back->speed_kmh != c->speed_kmh)
            std::abort();
    }

    // The transducer, motor and section frames, with the default layout and a 4-byte
    // big-endian signed one at the end of the frame.
    sprayd::can::PlantFrameLayout l;
    sprayd::can::PlantFrameLayout be = l;
    be.pressure_byte = 4;
    be.pressure_length = 4;
    be.pressure_signed = true;
    be.pressure_big_endian = true;
    for (const auto* layout : {&l, &be}) {
        if (const auto p = sprayd::can::decode_pressure(f, *layout); p && !std::isfinite(*p))
            std::abort();
        if (const auto u = sprayd::can::decode_motor(f, *layout); u && !std::isfinite(*u))
            std::abort();
        (void)sprayd::can::decode_sections(f, *layout);
    }
    return 0;
}
