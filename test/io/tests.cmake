# Tests of the io room (paths relative to test/).
