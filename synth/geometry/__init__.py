"""Configuration-space geometry of contacts at one configuration (paper section 2 and 3.2).

- :mod:`.contact`: one basic contact - C-face line, gap, contact frame, generalized friction cone (eqs. 1-3, 6-9);
- :mod:`.cedge`: two contacts - the C-edge and its tangent (eq. 4, Prop. 7); :mod:`.cface`: the C-face as a surface;
- :mod:`.desired`: the desired motion toward the goal and the modes it asks (Props. 5 and 7);
- :mod:`.state`: :class:`ContactState`, what the forward model and the commands need;
- :mod:`.detect`: which basic contacts hold at a configuration; :mod:`.symbolic`: CasADi gaps and curvatures;
- :mod:`.vec3`: plain-float 3-vector arithmetic for the control-rate paths; :mod:`.cone`: the distance from a point
  to a finitely generated cone (the wedging test).
"""
