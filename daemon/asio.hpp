// Boost.Asio, as this project includes it: Boost 1.74's awaitable.hpp uses std::exchange
// without including <utility>, which C++20 headers no longer pull in for it.
#pragma once

// clang-format off
#include <utility>
#include <boost/asio.hpp>
// clang-format on
