"""The multimodal policy (paper Sec. III-E): RGB + depth video to joint angles and gripper.

Files follow one concept each (the frame autoencoder it encodes frames with is
``d2a_bench.autoencoder``): ``configuration_policy`` (typed configs),
``modeling_policy`` (the policy network), ``data`` (training clips and
augmentations), ``training`` (the training loops and checkpoints) and
``inference`` (loading a checkpoint and predicting joints from a video).
"""
