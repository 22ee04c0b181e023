// shapelib's file hooks on memory (docs/RECORD.md, "Shapefile"): shapelib seeks before each
// record it writes, and through stdio each seek is a flush, a seek and often a read, some
// 0.7 million system calls for a 10-hour job. These hooks keep each file in memory while it
// is open and write it whole when shapelib closes it.
#pragma once

#include <shapefil.h>

namespace sprayd::record {

/// The hooks; a file opened for update ("r+b") is read whole first. A failed write at close
/// leaves the file short (the caller checks its size: shapelib ignores what close returns).
SAHooks memory_file_hooks();

}  // namespace sprayd::record
