# Tests of the history database and export.
