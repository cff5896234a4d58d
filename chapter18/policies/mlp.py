"""A small neural-network policy (Section 18.1): features -> tanh layers -> softmax, in numpy.

The interface of ``SoftmaxPolicy`` with one flat parameter vector theta, so Algorithm 18.1's
update theta <- theta + alpha * mean grad log pi applies unchanged; gradients by backpropagation.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from chapter18._validation import check_actions, check_array, check_callable, check_positive_int
from chapter18.policies.softmax import SoftmaxPolicy, softmax_unchecked
from chapter18.sampling import as_rng

__all__ = ["MLPPolicy"]


@dataclass(frozen=True)
class MLPPolicy:
    """pi_theta(a | s) = softmax(z(f(s))), z a network with tanh hidden layers of widths ``hidden``.
    theta is flat: layer by layer, the weights W (out, in) row by row, then the biases (out,).
    Book: Section 18.1 ("we might want to use a neural network" for the policy pi_theta)."""

    features: Callable[[np.ndarray], np.ndarray]  # f(s): (n, state_dim) -> (n, n_features)
    n_actions: int
    n_features: int
    hidden: tuple = (32,)  # hidden layer widths; () is the linear softmax with biases

    def __post_init__(self) -> None:
        check_callable("features", self.features)
        check_positive_int("n_actions", self.n_actions)
        check_positive_int("n_features", self.n_features)
        if isinstance(self.hidden, (str, bytes)) or not hasattr(self.hidden, "__iter__"):
            raise TypeError("hidden must be a sequence of layer widths, got "
                            f"{type(self.hidden).__name__}")
        widths = tuple(check_positive_int(f"hidden[{i}]", h) for i, h in enumerate(self.hidden))
        object.__setattr__(self, "hidden", widths)

    @property
    def layers(self) -> list[tuple[int, int]]:  # (inputs, outputs) of each layer
        sizes = (self.n_features, *self.hidden, self.n_actions)
        return list(zip(sizes[:-1], sizes[1:], strict=True))

    theta_shape = property(lambda self: (sum((i + 1) * o for i, o in self.layers),))  # (n_params,)

    def initial_theta(self, rng) -> np.ndarray:
        """Weights W ~ N(0, 1 / inputs), zero biases; ``rng`` an int seed or a Generator.
        Book: Section 18.1 (the book is silent on the network's initialization)."""
        rng = as_rng(rng)
        return np.concatenate([np.r_[rng.normal(0.0, i**-0.5, i * o), np.zeros(o)]
                               for i, o in self.layers])

    def check_theta(self, theta, name: str = "theta") -> np.ndarray:
        """theta checked: flat, (n_parameters,), finite. Book: Section 18.1's theta."""
        return check_array(name, theta, shape=self.theta_shape)

    def weights(self, theta) -> list[tuple[np.ndarray, np.ndarray]]:
        """theta as (W (out, in), b (out,)) per layer, views. Book: Section 18.1's theta."""
        theta, out, start = self.check_theta(theta), [], 0
        for i, o in self.layers:
            W, b = theta[start : start + i * o], theta[start + i * o : start + (i + 1) * o]
            out.append((W.reshape(o, i), b))
            start += (i + 1) * o
        return out

    @staticmethod
    def _forward(weights, F) -> tuple[list[np.ndarray], np.ndarray]:
        """The layer inputs [f(s), h_1, ...] and the logits, for ``weights(theta)`` and F."""
        *hidden, (W_out, b_out) = weights
        h = [F]
        for W, b in hidden:
            h.append(np.tanh(h[-1] @ W.T + b))
        return h, h[-1] @ W_out.T + b_out

    # the same as for the linear softmax, around the network's logits
    feature_matrix = SoftmaxPolicy.feature_matrix
    log_probabilities = SoftmaxPolicy.log_probabilities
    probabilities = SoftmaxPolicy.probabilities
    sample = SoftmaxPolicy.sample
    sampler = SoftmaxPolicy.sampler
    log_likelihood = SoftmaxPolicy.log_likelihood

    def logits(self, theta, states) -> np.ndarray:
        """The network's outputs z(f(s)), shape (n, n_actions). Book: Section 18.1's network."""
        return self._forward(self.weights(theta), self.feature_matrix(states))[1]

    def grad_log_pi(self, theta, actions, states) -> np.ndarray:
        """Per-pair gradients of log pi_theta(a | s) by backpropagation, shape (n, theta.size).
        At the output d log pi(a | s) / d z_b = 1[a = b] - pi(b | s); each tanh layer passes the
        error back through W^T and 1 - h^2. Book: the gradient Algorithm 18.1 takes."""
        weights, F = self.weights(theta), self.feature_matrix(states)
        a = check_actions("actions", actions, self.n_actions, F.shape[0])
        h, z = self._forward(weights, F)
        delta = -softmax_unchecked(z)
        delta[np.arange(a.shape[0]), a] += 1.0
        grads = []
        for layer, (W, _) in reversed(list(enumerate(weights))):
            dW = (delta[:, :, None] * h[layer][:, None, :]).reshape(a.shape[0], -1)
            grads += [delta, dW]  # d/db, d/dW
            if layer:
                delta = (delta @ W) * (1.0 - h[layer] ** 2)
        return np.concatenate(grads[::-1], axis=1)
