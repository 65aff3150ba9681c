"""The ``paper`` config's backbone: a pretrained CogVideoX(-Fun) through diffusers, with the paper's changes.

``configuration_cogvideox`` (its settings), ``modeling_cogvideox`` (the paper's changes on the
pretrained transformer), ``pipeline_cogvideox`` (loading a pretrained folder and a checkpoint on it,
sampling), ``training_cogvideox`` (fine-tuning) and ``random_cogvideox`` (a toy random folder for
tests and CPU trials).
"""
