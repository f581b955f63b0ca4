# Tests of the core room (paths relative to test/).
