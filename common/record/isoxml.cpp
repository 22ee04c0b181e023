#include "record/isoxml.hpp"

#include <zip.h>

#include <stdexcept>

#include "record/isoxml_parts.hpp"

namespace sprayd::record {

namespace {
[[noreturn]] void fail(const std::filesystem::path& out, const std::string& what) {
    throw std::runtime_error("cannot write " + out.string() + ": " + what +
                             "; check that its folder exists and can be written");
}

void add(zip_t* z, const std::filesystem::path& out, const std::string& name,
         const std::string& data) {
    // The buffer is read at zip_close(): `data` outlives it in the caller.
    zip_source_t* src = zip_source_buffer(z, data.data(), data.size(), 0);
    if (src == nullptr) fail(out, zip_strerror(z));
    const zip_int64_t index =
        zip_file_add(z, name.c_str(), src, ZIP_FL_OVERWRITE | ZIP_FL_ENC_UTF_8);
    if (index < 0) {
        zip_source_free(src);
        fail(out, zip_strerror(z));
    }
    // Deflate at level 6: libzip's default (9) took three times as long for 1 % less (a 10-hour
    // job).
    zip_set_file_compression(z, static_cast<zip_uint64_t>(index), ZIP_CM_DEFLATE, 6);
    // rw-r--r-- when unpacked (libzip's default is rw-rw-rw-).
    zip_file_set_external_attributes(z, static_cast<zip_uint64_t>(index), 0, ZIP_OPSYS_UNIX,
                                     0100644u << 16);
}
}  // namespace

TaskData isoxml_taskdata(const JobData& job, const AsApplied& map) {
    TaskData out;
    isoxml::TimeLog log = isoxml::time_log(job, map);
    out.tlg_xml = isoxml::to_xml(log.header);
    out.tlg_bin = std::move(log.bin);
    out.records = log.records;
    out.taskdata_xml = isoxml::to_xml(isoxml::task_data(job, out.tlg_bin.size()));
    return out;
}

void write_isoxml(const JobData& job, const AsApplied& map, const std::filesystem::path& zip_out) {
    const TaskData files = isoxml_taskdata(job, map);
    int err = 0;
    zip_t* z = zip_open(zip_out.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
    if (z == nullptr) {
        zip_error_t e;
        zip_error_init_with_code(&e, err);
        const std::string what = zip_error_strerror(&e);
        zip_error_fini(&e);
        fail(zip_out, what);
    }
    try {
        if (zip_dir_add(z, "TASKDATA", ZIP_FL_ENC_UTF_8) < 0) fail(zip_out, zip_strerror(z));
        add(z, zip_out, "TASKDATA/TASKDATA.XML", files.taskdata_xml);
        add(z, zip_out, "TASKDATA/" + isoxml::kTimeLogName + ".XML", files.tlg_xml);
        add(z, zip_out, "TASKDATA/" + isoxml::kTimeLogName + ".BIN", files.tlg_bin);
    } catch (...) {
        zip_discard(z);
        throw;
    }
    if (zip_close(z) < 0) {
        const std::string what = zip_strerror(z);
        zip_discard(z);
        fail(zip_out, what);
    }
}

}  // namespace sprayd::record
