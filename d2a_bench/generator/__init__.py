"""The Draw2Act generator (paper Sec. III), ``--method ours``, at a size two CPU cores can train.

One concept per file, as the policy: ``configuration_generator`` (configs, the
ablation variants, the ``tiny`` and ``paper`` presets), ``interface`` (the
pipeline protocol both backbones satisfy), ``conditioning`` (what a case gives
the model), ``text_encoder`` (prompt features), ``modeling_unet`` (the tiny
config's video U-Net with the fusion block), ``pipeline`` (sampling a case's
video), ``autoencoder_training`` and ``training`` (the two stages of
``train-generator``; the frame autoencoder itself is ``d2a_bench.autoencoder``),
``validation`` (samples and figures during training), ``checkpoint`` (files,
loading, resuming, release copies) and ``card`` (model cards).
The paper config, a pretrained CogVideoX through diffusers: ``modeling_cogvideox``
(the paper's changes on the pretrained transformer), ``pipeline_cogvideox``
(loading a pretrained folder, sampling), ``training_cogvideox`` (fine-tuning)
and ``random_cogvideox`` (a toy random folder for tests and CPU trials).

Departures from the paper in the tiny config, each explained where it is made:

- The autoencoder is a per-frame convolutional one trained here (no pretrained
  3-D causal VAE offline).
- The network predicts x0, with the epsilon objective's weight truncated
  (``training``).
- Offline stand-ins for T5 and DINOv2 by default (``text_encoder``,
  ``conditioning.object_features``); the real ones load from local weights.
- Frame 0 of every video is the case's first frame, given to every method.
"""
