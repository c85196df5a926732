"""What a problem is, before any computation: polygons, poses, contact kinds and specs, damping, command and
uncertainty, tasks. Validated once when built (:mod:`synth.io` reads files into these), so that every other layer can
trust them.

- :mod:`.polygon` (:class:`Polygon`, placement), :mod:`.simple` (simple-polygon validation), :mod:`.overlap`
  (penetration and depth);
- :mod:`.kinds`: the contact-kind registry (type A, type B);
- :mod:`.problem`: :class:`Problem`, :class:`Pose`, :class:`ContactSpec`, :class:`CommandSpec`, :class:`Uncertainty`;
- :mod:`.damping`: the one check of the damping matrix; :mod:`.task`: :class:`Task`.
"""
