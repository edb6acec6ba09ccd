"""TorchRL transforms and the tracking reward of the paper."""

from mol_torchrl.transforms.tracking_reward import TrackingRewardConfig, normalized_reward, tracking_reward

__all__ = ["TrackingRewardConfig", "normalized_reward", "tracking_reward"]
