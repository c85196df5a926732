"""Developer tools that are not part of the synth package (the mutation-testing driver)."""
