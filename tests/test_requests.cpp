// The request table against docs/PROTOCOL.md: the documentation lists exactly the table's
// requests, with the same access.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "requests.hpp"

using sprayd::daemon::Access;
using sprayd::daemon::request_table;

namespace {
std::string protocol_md() {
    std::ifstream in(SPRAYD_SOURCE_DIR "/docs/PROTOCOL.md");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// The `code` words of the text between `from` and the next `until`.
std::set<std::string> names_between(const std::string& doc, const std::string& from,
                                    const std::string& until) {
    const auto a = doc.find(from);
    EXPECT_NE(a, std::string::npos) << from;
    const auto b = doc.find(until, a + from.size());
    const std::string part = doc.substr(a + from.size(), b - a - from.size());
    std::set<std::string> out;
    const std::regex word("`([a-z_]+)`");
    for (std::sregex_iterator it(part.begin(), part.end(), word), end; it != end; ++it)
        out.insert((*it)[1]);
    return out;
}

std::set<std::string> table_names(std::optional<Access> only) {
    std::set<std::string> out;
    for (const auto& r : request_table())
        if (!only || r.access == *only) out.insert(std::string(r.name));
    return out;
}
}  // namespace

TEST(Requests, NamesAreUniqueAndEachHasAHandler) {
    std::set<std::string> seen;
    for (const auto& r : request_table()) {
        EXPECT_TRUE(seen.insert(std::string(r.name)).second) << r.name;
        EXPECT_NE(r.handle, nullptr) << r.name;
    }
    EXPECT_GE(seen.size(), 15u);
}

TEST(Requests, ProtocolDocSectionsAreTheTable) {
    const std::string doc = protocol_md();
    const auto from = doc.find("\n## Requests");
    ASSERT_NE(from, std::string::npos);
    const auto to = doc.find("\n## ", from + 5);
    const std::string part = doc.substr(from, to - from);
    std::set<std::string> sections;
    const std::regex heading("\n### ([a-z_]+)");
    for (std::sregex_iterator it(part.begin(), part.end(), heading), end; it != end; ++it)
        sections.insert((*it)[1]);
    EXPECT_EQ(sections, table_names(std::nullopt));
}

TEST(Requests, ProtocolDocAuthorizationListsAreTheTable) {
    const std::string doc = protocol_md();
    auto read_only = names_between(doc, "**Read-only requests**", "(`sprayctl analyze`");
    EXPECT_EQ(read_only, table_names(Access::read_only));
    EXPECT_EQ(names_between(doc, "Every other request is a write:", "A test checks"),
              table_names(Access::write));
}
