# Tests of the registration room (paths relative to test/).
