# Tests of the controllers and the control benchmark.
