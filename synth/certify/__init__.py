"""What synth can promise about a command: every margin is a guarantee (the forward model's outcome is unique and in
the desired modes throughout).

- :mod:`.scenarios`: points of the uncertainty set (perturbed friction, normals, contact points);
- :mod:`.breakpoints`: where the outcome can change as the friction coefficient varies (exact);
- :mod:`.margins`: :class:`Margins` - the friction interval, normal-angle and position tolerances, the certified
  scale of the uncertainty set.
"""
