# Tests of the frontend room (paths relative to test/).
