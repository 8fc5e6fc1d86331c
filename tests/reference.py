"""Independent numpy versions of the networks and equations under test."""

import numpy as np


def mlp(params: dict, x: np.ndarray) -> np.ndarray:
    """A flax ``MLP`` (Dense_0..Dense_n, ReLU between) evaluated in float64 numpy."""
    layers = [params[f"Dense_{i}"] for i in range(len(params))]
    h = np.asarray(x, np.float64)
    for i, layer in enumerate(layers):
        h = h @ np.asarray(layer["kernel"], np.float64) + np.asarray(layer["bias"], np.float64)
        if i < len(layers) - 1:
            h = np.maximum(h, 0.0)
    return h


def twin_q(critic_params: dict, obs, action) -> np.ndarray:
    x = np.concatenate([obs, action], axis=-1)
    return np.stack([mlp(critic_params["params"][f"MLP_{i}"], x)[:, 0] for i in range(2)])


def tanh_gaussian_sample(actor_params: dict, obs, noise, log_std_bounds=(-20.0, 2.0)):
    """Action and log-probability of ``tanh(mu + sigma * noise)`` (change of variables)."""
    out = mlp(actor_params["params"]["MLP_0"], obs)
    mean, log_std = np.split(out, 2, axis=-1)
    log_std = np.clip(log_std, *log_std_bounds)
    pre = mean + np.exp(log_std) * noise
    gauss = -0.5 * noise**2 - log_std - 0.5 * np.log(2 * np.pi)
    log_det = np.log(1.0 - np.tanh(pre) ** 2)
    return np.tanh(pre), (gauss - log_det).sum(-1)
