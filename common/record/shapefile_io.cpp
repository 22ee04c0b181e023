#include "record/shapefile_io.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace sprayd::record {

namespace {
struct MemoryFile {
    std::string name;
    std::vector<char> data;
    std::size_t at = 0;
    bool changed = false;
};

MemoryFile* mem(SAFile f) {
    return reinterpret_cast<MemoryFile*>(f);
}

SAFile open_file(const char* name, const char* mode) {
    auto* f = new MemoryFile{name, {}, 0, false};
    if (mode[0] == 'w') {
        f->changed = true;  // created, even if nothing is written
    } else {
        std::ifstream in(name, std::ios::binary);
        if (!in) {
            delete f;
            return nullptr;
        }
        f->data.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    return reinterpret_cast<SAFile>(f);
}

SAOffset read_file(void* p, SAOffset size, SAOffset n, SAFile file) {
    MemoryFile* f = mem(file);
    if (size == 0) return 0;
    const std::size_t left = f->at < f->data.size() ? f->data.size() - f->at : 0;
    const std::size_t items = std::min<std::size_t>(n, left / size);
    std::memcpy(p, f->data.data() + f->at, items * size);
    f->at += items * size;
    return items;
}

SAOffset write_file(void* p, SAOffset size, SAOffset n, SAFile file) {
    MemoryFile* f = mem(file);
    const std::size_t bytes = size * n;
    if (f->data.size() < f->at + bytes) f->data.resize(f->at + bytes);
    std::memcpy(f->data.data() + f->at, p, bytes);
    f->at += bytes;
    f->changed = true;
    return n;
}

SAOffset seek_file(SAFile file, SAOffset offset, int whence) {
    MemoryFile* f = mem(file);
    const std::size_t base = whence == SEEK_CUR ? f->at : whence == SEEK_END ? f->data.size() : 0;
    f->at = base + offset;
    return 0;
}

SAOffset tell_file(SAFile file) {
    return mem(file)->at;
}

int flush_file(SAFile) {
    return 0;
}

int close_file(SAFile file) {
    MemoryFile* f = mem(file);
    int rc = 0;
    if (f->changed) {
        std::ofstream out(f->name, std::ios::binary | std::ios::trunc);
        out.write(f->data.data(), static_cast<std::streamsize>(f->data.size()));
        rc = out ? 0 : EOF;
    }
    delete f;
    return rc;
}
}  // namespace

SAHooks memory_file_hooks() {
    SAHooks h;
    SASetupDefaultHooks(&h);  // Remove, Error and Atof as they are
    h.FOpen = open_file;
    h.FRead = read_file;
    h.FWrite = write_file;
    h.FSeek = seek_file;
    h.FTell = tell_file;
    h.FFlush = flush_file;
    h.FClose = close_file;
    return h;
}

}  // namespace sprayd::record
