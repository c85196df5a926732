"""Running commands: closed-loop simulation with the forward model as the plant (:mod:`.simulation`), perturbed
plants (:mod:`.plant`), tasks of several steps (:mod:`.task`), Monte Carlo sweeps with records that survive
interruption (:mod:`.sweep`, :mod:`.records`, :mod:`.pool`), and the assessment of one command
(:mod:`.assessment`: the command, its outcome and margins, as ``synth command`` and the report show them)."""
