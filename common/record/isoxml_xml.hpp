// The XML of ISO 11783-10 task data as a small tree of elements with attributes, written out
// with the text escaped (docs/RECORD.md). Pure code.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace sprayd::record::isoxml {

struct Element {
    std::string tag;
    std::vector<std::pair<std::string, std::string>> attributes;
    std::vector<Element> children;

    explicit Element(std::string t) : tag(std::move(t)) {}
    Element& set(std::string name, std::string value);
    Element& add(Element child);
};

/// A DDI as the XML writes it: four upper-case hex digits.
std::string ddi_hex(std::uint16_t ddi);

/// `unix_ms` as xs:dateTime in local time with its offset, to the second
/// (2026-12-17T12:41:20+01:00).
std::string local_datetime(std::int64_t unix_ms);

/// The document: an XML declaration and `root`, one element a line, indented by two.
std::string to_xml(const Element& root);

}  // namespace sprayd::record::isoxml
