# (filled in by the tests/client work)
