// A job as ISO 11783-10 task data (ISOXML, docs/RECORD.md): a zip holding TASKDATA/ with
// TASKDATA.XML (the task, its field, crop, operator and products, the sprayer's device
// description and the totals) and the time log TLG00001.XML + TLG00001.BIN (time, position and
// the logged values per stored position). A pure function of the loaded job.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "record/as_applied.hpp"
#include "record/job_data.hpp"

namespace sprayd::record {

/// The files of the TASKDATA/ folder, by name.
struct TaskData {
    std::string taskdata_xml, tlg_xml, tlg_bin;
    std::size_t records = 0;  // in the time log
};

/// TASKDATA.XML, TLG00001.XML and TLG00001.BIN of `job` (the map gives the plane in which the
/// running totals are measured), times in the local time zone.
TaskData isoxml_taskdata(const JobData& job, const AsApplied& map);

/// The task data zipped to `zip_out` (replaced if there); throws std::runtime_error naming
/// the file when it cannot be written.
void write_isoxml(const JobData& job, const AsApplied& map, const std::filesystem::path& zip_out);

}  // namespace sprayd::record
