"""Tests of synth (a package, so that test modules can share ``tests.strategies``)."""
