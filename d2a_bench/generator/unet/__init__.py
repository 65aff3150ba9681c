"""The ``tiny`` config's backbone: a video U-Net trained from scratch on 2 CPU cores.

``configuration_unet`` (its settings), ``modeling_unet`` (the network with the fusion block),
``pipeline_unet`` (loading a checkpoint, sampling a case's video) and ``training_unet`` (the two
stages of ``train-generator``: the frame autoencoder, ``d2a_bench.autoencoder``, then the denoiser).
"""
