#include "paths.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace sprayd::daemon {

namespace fs = std::filesystem;

std::optional<std::string> make_last_directory(const std::string& file, mode_t mode,
                                               const std::string& what) {
    const fs::path dir = fs::path(file).parent_path();
    std::error_code ec;
    if (dir.empty() || fs::exists(dir, ec)) return std::nullopt;
    const fs::path above = dir.parent_path();
    if (!above.empty() && !fs::is_directory(above, ec))
        throw std::runtime_error(
            "cannot make the directory for " + what + " " + file + ": " + above.string() +
            " does not exist. sprayd makes only the last directory of a path; check the path "
            "for a typo, or make " +
            above.string() + " first");
    if (::mkdir(dir.c_str(), mode) != 0 && errno != EEXIST)
        throw std::runtime_error("cannot make the directory " + dir.string() + " for " + what +
                                 ": " + std::strerror(errno));
    ::chmod(dir.c_str(), mode);  // whatever the umask
    return dir.string();
}

}  // namespace sprayd::daemon
