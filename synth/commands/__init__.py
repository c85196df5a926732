"""Commanded velocities ``v_c``: the paper's closed form and the QP synthesizer.

- :mod:`.result`: :class:`Command`, :class:`SolverInfo`;
- :mod:`.closed_form`: Props. 5-8 with the errata corrected;
- :mod:`.qp`: the command QP built as data, solved by a backend registry and checked against its KKT conditions;
- :mod:`.max_margin`: the command with the largest certified scale; :mod:`.synthesize`: ``synthesize()`` by objective.
"""
