"""The frame autoencoder: frames to a latent grid and back, used by the policy and the generator.

``configuration_autoencoder`` (its shape), ``modeling_autoencoder`` (the network) and
``training_autoencoder`` (the one loop that trains it, for both users). The
policy (``d2a_bench.policy``) trains one as its first stage and fine-tunes a copy of its
encoder; the tiny generator (``d2a_bench.generator``) trains one at 4x compression with 4
latent channels and diffuses in its latents. Checkpoints store the configuration as a plain
dict, so moving these modules here changed no checkpoint.
"""
