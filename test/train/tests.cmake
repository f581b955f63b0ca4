# Tests of the train room (paths relative to test/).
