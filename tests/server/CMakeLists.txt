# (filled in by the tests/server work)
