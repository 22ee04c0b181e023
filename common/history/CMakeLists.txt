# The history database: schema and migrations, the writer thread, export.
find_package(SQLite3 REQUIRED)
add_library(sprayd_history STATIC sqlite.cpp schema.cpp export.cpp writer.cpp)
target_include_directories(sprayd_history PUBLIC ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(sprayd_history PUBLIC SQLite::SQLite3 nlohmann_json::nlohmann_json
                                              Threads::Threads PRIVATE sprayd_warnings)
