"""The Draw2Act generator (paper Sec. III), ``--method ours``, at a size two CPU cores can train.

A shared core plus one sub-package per backbone. Shared (importing neither backbone):
``configuration_generator`` (``GeneratorConfig``, which composes both backbones' plain-data
settings, the presets, the training settings), ``variants`` (the conditioning schemes, one
file each, one registry), ``conditioning`` (what a case gives the model), ``text_encoder``
(prompt features), ``layers`` (the fusion block, attention), ``data`` (training videos),
``validation`` (samples and figures during training), ``checkpoint`` (the format, reading,
resuming, release copies), ``card`` (model cards) and ``interface`` (``GeneratorPipeline``,
the protocol both pipelines satisfy). The backbones: ``unet`` (the ``tiny`` config's video
U-Net, trained from scratch here) and ``cogvideox`` (the ``paper`` config, a pretrained
CogVideoX through diffusers). ``factory`` (``load_generator``, ``train_generator``) is the
only module that knows both. The frame autoencoder is ``d2a_bench.autoencoder``.

Departures from the paper in the tiny config, each explained where it is made:

- The autoencoder is a per-frame convolutional one trained here (no pretrained
  3-D causal VAE offline).
- The network predicts x0, with the epsilon objective's weight truncated
  (``unet.training_unet``).
- Offline stand-ins for T5 and DINOv2 by default (``text_encoder``,
  ``conditioning.object_features``); the real ones load from local weights.
- Frame 0 of every video is the case's first frame, given to every method.
"""
