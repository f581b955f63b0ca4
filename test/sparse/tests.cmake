# Tests of the sparse room (paths relative to test/).
