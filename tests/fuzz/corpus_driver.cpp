// The fuzz targets' main in the ordinary (gcc) build: every file of the directories (or the
// files) named on the command line goes once through LLVMFuzzerTestOneInput. It keeps the
// targets compiling and their corpora passing with no clang around; scripts/fuzz is where the
// real fuzzing happens.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {
int run_file(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    if (!in) {
        std::fprintf(stderr, "%s: cannot read\n", p.c_str());
        return 1;
    }
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
    // A copy of its own, as libFuzzer gives: a read past the end lands outside it.
    const std::vector<std::uint8_t> input(bytes.begin(), bytes.end());
    LLVMFuzzerTestOneInput(input.data(), input.size());
    return 0;
}
}  // namespace

int main(int argc, char** argv) {
    namespace fs = std::filesystem;
    int failures = 0, inputs = 0;
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s CORPUS_DIR_OR_FILE...\n", argv[0]);
        return 2;
    }
    for (int i = 1; i < argc; ++i) {
        const fs::path arg(argv[i]);
        std::vector<fs::path> files;
        if (fs::is_directory(arg)) {
            for (const auto& e : fs::directory_iterator(arg))
                if (e.is_regular_file()) files.push_back(e.path());
        } else {
            files.push_back(arg);
        }
        std::sort(files.begin(), files.end());
        for (const auto& f : files) {
            failures += run_file(f);
            ++inputs;
        }
    }
    std::printf("%d inputs run, %d unreadable\n", inputs, failures);
    // An empty corpus means the directory is wrong, not that all is well.
    return failures == 0 && inputs > 0 ? 0 : 1;
}
