"""Draw2Act's trajectory conditioning (paper Sec. III-B) as pure functions.

- :mod:`.trajectory_ops`: checking, resampling and rescaling ``q = (x, y, d)``;
- :mod:`.reference`: the reference image ``I_0^ref`` and its ablation variants;
- :mod:`.object_features`: object features propagated along the trajectory (``y_dino``);
- :mod:`.case`: the ``Case`` record a method sees.
"""
