"""Files in and out: problem and task files (TOML) read and validated into :mod:`synth.model` objects, outputs
written atomically with a manifest (:mod:`.outputs`), and progress lines on the terminal (:mod:`.progress`)."""
