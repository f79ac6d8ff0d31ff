"""Independent references for path quality, used by tests and benchmarks, not by the planners."""
