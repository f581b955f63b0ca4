# Tests of the synth room (paths relative to test/).
