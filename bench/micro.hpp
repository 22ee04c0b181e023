// `spraybench micro`: Google Benchmark micro figures (simulator speed, controller step cost).
#pragma once

namespace sprayd::bench {
int run_micro(int argc, char** argv);
}
