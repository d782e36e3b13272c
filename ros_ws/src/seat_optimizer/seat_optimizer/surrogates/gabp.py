"""The paper's GA-BP network (Section 5.1, Table 3): a 4-H-2 tanh network whose weights a
genetic algorithm initialises and backpropagation refines (torch), with an optional bounded
output layer and weight decay. Many networks (CV folds, seeds, ensemble members) train as
one batch. The surrogate built on it: gabp_surrogate.py; the algorithm: docs/optimizer.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, make_dataclass

import numpy as np
import torch

from seat_common.settings import load_specs

from ..cancel import Cancel, check_cancel
from .base import Progress

# refusal limits of the combined sizes (each setting's own range is in the table)
MAX_TENSOR_ELEMENTS = 5e7  # GA: networks x population x samples x hidden (float32)
MAX_GA_WORK = 2e10  # GA: that x generations
MAX_BP_WORK = 5e10  # BP: networks x samples x hidden x epochs

GABP_SETTINGS = load_specs("seat_optimizer.surrogates", "gabp.yaml")  # defaults: Table 3

# GABPSettings(hidden_neurons=5, ga_population=50, ...): the table's settings and defaults
GABPSettings = make_dataclass(
    "GABPSettings",
    [(s.name, type(s.default), field(default=s.default)) for s in GABP_SETTINGS.values()],
    frozen=True,
    namespace={
        "__doc__": "The GA-BP settings (GABP_SETTINGS; defaults = paper Table 3).",
        "from_settings": classmethod(lambda cls, s: cls(**{k: s[k] for k in GABP_SETTINGS})),
    },
)
GABPSettings.__module__ = __name__

OUTPUT_BOUND = 1.25  # bounded output layer: B tanh(a / B), the training range is [-1, 1]
GENE_INIT = 1.0  # initial genes ~ U(-GENE_INIT, GENE_INIT)
GENE_BOUND = 5.0  # genes clipped to [-GENE_BOUND, GENE_BOUND]
MUTATION_SIGMA = 0.5  # initial Gaussian mutation step (normalised weight units)
BLEND_EXTENSION = 0.25  # a ~ U(-d, 1 + d) in intermediate recombination


def n_weights(n_in: int = 4, hidden: int = 5, n_out: int = 2) -> int:
    """Number of weights and biases of an n_in-hidden-n_out network (4-5-2: 37)."""
    return n_in * hidden + hidden + hidden * n_out + n_out


def unpack(genomes: torch.Tensor, n_in: int, hidden: int, n_out: int):
    """(..., G) genomes -> W1 (..., n_in, H), b1 (..., H), W2 (..., H, n_out), b2 (..., n_out)."""
    lead = genomes.shape[:-1]
    i = 0
    W1 = genomes[..., i : i + n_in * hidden].reshape(*lead, n_in, hidden)
    i += n_in * hidden
    b1 = genomes[..., i : i + hidden]
    i += hidden
    W2 = genomes[..., i : i + hidden * n_out].reshape(*lead, hidden, n_out)
    i += hidden * n_out
    b2 = genomes[..., i : i + n_out]
    return W1, b1, W2, b2


def output_layer(a: torch.Tensor, bounded: bool) -> torch.Tensor:
    """The output activation: linear (the paper's) or bounded, B tanh(a / B)."""
    return OUTPUT_BOUND * torch.tanh(a / OUTPUT_BOUND) if bounded else a


def weight_penalty(genomes: torch.Tensor, n_in: int, hidden: int, n_out: int) -> torch.Tensor:
    """Mean square of the weights (not the biases) of each genome, shape genomes.shape[:-1]."""
    W1, _, W2, _ = unpack(genomes, n_in, hidden, n_out)
    sq = (W1**2).sum((-1, -2)) + (W2**2).sum((-1, -2))
    return sq / (n_in * hidden + hidden * n_out)


def batched_forward(
    genomes: torch.Tensor, X: torch.Tensor, hidden: int, n_out: int = 2, bounded: bool = False
) -> torch.Tensor:
    """Outputs of M x P networks on the same inputs in one pass.

    genomes (M, P, G), X (n, n_in) normalised -> (M, P, n, n_out) normalised.
    """
    W1, b1, W2, b2 = unpack(genomes, X.shape[-1], hidden, n_out)
    H = torch.tanh(torch.einsum("nd,mpdh->mpnh", X, W1) + b1[:, :, None, :])
    return output_layer(torch.einsum("mpnh,mpho->mpno", H, W2) + b2[:, :, None, :], bounded)


@dataclass(frozen=True)
class TrainingBatch:
    """What M networks are trained on, together: X (n, n_in) normalised inputs (shared),
    Y (M, n, n_out) normalised targets (per network), mask (M, n) 1 for training samples,
    the hidden layer size, the output layer (`bounded`) and the weight decay (M,) or None.
    """

    X: torch.Tensor
    Y: torch.Tensor
    mask: torch.Tensor
    hidden: int
    bounded: bool = False
    decay: torch.Tensor | None = None


def batched_mse(genomes: torch.Tensor, batch: TrainingBatch) -> torch.Tensor:
    """Training loss of every individual (M, P, G) of every network, shape (M, P): the MSE
    over the network's samples, plus decay x the mean square weight when given.
    """
    X, Y, hidden = batch.X, batch.Y, batch.hidden
    out = batched_forward(genomes, X, hidden, Y.shape[-1], batch.bounded)
    err = ((out - Y[:, None]) ** 2).sum(-1)  # (M, P, n)
    w = batch.mask[:, None, :]
    loss = (err * w).sum(-1) / (w.sum(-1) * Y.shape[-1])
    if batch.decay is not None:
        penalty = weight_penalty(genomes, X.shape[-1], hidden, Y.shape[-1])
        loss = loss + batch.decay[:, None] * penalty
    return loss


def forward_single(
    genome: torch.Tensor, X: torch.Tensor, hidden: int, n_out: int = 2, bounded: bool = False
) -> torch.Tensor:
    """Reference per-individual forward pass (no batching), (n, n_out)."""
    W1, b1, W2, b2 = unpack(genome, X.shape[-1], hidden, n_out)
    return output_layer(torch.tanh(X @ W1 + b1) @ W2 + b2, bounded)


def _input_scale(X, log_inputs: bool) -> np.ndarray:
    X = np.atleast_2d(np.asarray(X, float))
    return np.log(X) if log_inputs else X


def _to_pm1(v, lo, hi):
    return 2.0 * (v - lo) / (hi - lo) - 1.0


def _from_pm1(v, lo, hi):
    return lo + (v + 1.0) * 0.5 * (hi - lo)


def genetic_search(
    batch: TrainingBatch,
    settings: GABPSettings,
    generator: torch.Generator,
    progress: Progress | None = None,
    cancel: Cancel | None = None,
):
    """GA over the genomes of M networks at once, in the dtype of X (float32 is faster and
    ample for a fitness ranking); fitness = `batched_mse` on `batch`.

    Returns (best genomes (M, G), best training error per generation (M, generations + 1));
    entry 0 is the best of the random initial population, and with elitism the sequence
    never increases.
    """
    M = batch.Y.shape[0]
    P, G = settings.ga_population, n_weights(batch.X.shape[-1], batch.hidden, batch.Y.shape[-1])
    dt = batch.X.dtype
    pop = (torch.rand((M, P, G), generator=generator, dtype=dt) * 2 - 1) * GENE_INIT
    fit = batched_mse(pop, batch)
    history = [fit.min(dim=1).values]
    n_child = P - 1
    n_pairs = (n_child + 1) // 2
    rows = torch.arange(M)[:, None]
    for g in range(settings.ga_generations):
        check_cancel(cancel, "ga", g)
        best = fit.argmin(dim=1)
        elite = pop[torch.arange(M), best][:, None, :]
        # binary tournaments for 2 n_pairs parents
        a = torch.randint(P, (M, 2 * n_pairs), generator=generator)
        b = torch.randint(P, (M, 2 * n_pairs), generator=generator)
        win = torch.where(fit[rows, a] <= fit[rows, b], a, b)
        parents = pop[rows, win]  # (M, 2 n_pairs, G)
        p1, p2 = parents[:, 0::2], parents[:, 1::2]
        alpha = (
            torch.rand((M, n_pairs, G), generator=generator, dtype=dt) * (1 + 2 * BLEND_EXTENSION)
            - BLEND_EXTENSION
        )
        do_cross = (
            torch.rand((M, n_pairs, 1), generator=generator, dtype=dt) < settings.ga_crossover
        )
        c1 = torch.where(do_cross, alpha * p1 + (1 - alpha) * p2, p1)
        c2 = torch.where(do_cross, (1 - alpha) * p1 + alpha * p2, p2)
        children = torch.cat([c1, c2], dim=1)[:, :n_child]
        sigma = MUTATION_SIGMA * (1.0 - 0.9 * g / max(1, settings.ga_generations))
        mutate = torch.rand(children.shape, generator=generator, dtype=dt) < settings.ga_mutation
        idx = mutate.nonzero(as_tuple=True)
        children = children.index_put(
            idx, children[idx] + torch.randn(idx[0].shape, generator=generator, dtype=dt) * sigma
        )
        children = torch.clamp(children, -GENE_BOUND, GENE_BOUND)
        pop = torch.cat([elite, children], dim=1)
        fit = batched_mse(pop, batch)
        history.append(fit.min(dim=1).values)
        if progress is not None:
            progress("ga", g + 1, (g + 1) / settings.ga_generations)
    best = fit.argmin(dim=1)
    return pop[torch.arange(M), best].clone(), torch.stack(history, dim=1)


def loss_and_gradient(w: torch.Tensor, batch: TrainingBatch, val_mask: torch.Tensor | None = None):
    """Per-network training loss (M,) (`batched_mse`) and its gradient (M, G) by
    backpropagation, written out for the 2-layer network (equal to torch.autograd's,
    tested; faster than autograd at these sizes).  w (M, G). With val_mask (M, n) also the
    MSE on those samples (M,).
    """
    X, Y, mask, hidden = batch.X, batch.Y, batch.mask, batch.hidden
    bounded, decay = batch.bounded, batch.decay
    n_in, n_out = X.shape[-1], Y.shape[-1]
    W1, b1, W2, b2 = unpack(w, n_in, hidden, n_out)
    H = torch.tanh(torch.einsum("nd,mdh->mnh", X, W1) + b1[:, None, :])
    out = output_layer(torch.bmm(H, W2) + b2[:, None, :], bounded)
    cnt = mask.sum(-1) * n_out  # (M,)
    r = (out - Y) * mask[:, :, None]
    loss = (r * r).sum((-1, -2)) / cnt
    dout = 2.0 * r / cnt[:, None, None]  # (M, n, n_out)
    if bounded:  # d(B tanh(a / B)) / da = 1 - (out / B)^2
        dout = dout * (1.0 - (out / OUTPUT_BOUND) ** 2)
    gW2 = torch.bmm(H.transpose(1, 2), dout)
    gb2 = dout.sum(1)
    dZ = torch.bmm(dout, W2.transpose(1, 2)) * (1.0 - H * H)
    gW1 = torch.einsum("nd,mnh->mdh", X, dZ)
    gb1 = dZ.sum(1)
    if decay is not None:
        scale = (2.0 * decay / (n_in * hidden + hidden * n_out))[:, None, None]
        loss = loss + decay * weight_penalty(w, n_in, hidden, n_out)
        gW1, gW2 = gW1 + scale * W1, gW2 + scale * W2
    grad = torch.cat([gW1.reshape(len(w), -1), gb1, gW2.reshape(len(w), -1), gb2], dim=1)
    if val_mask is None:
        return loss, grad
    rv = (out - Y) * val_mask[:, :, None]
    val = (rv * rv).sum((-1, -2)) / (val_mask.sum(-1).clamp(min=1.0) * n_out)
    return loss, grad, val


ADAM_BETAS = (0.9, 0.999)
ADAM_EPS = 1e-8


def backpropagate(
    genomes: torch.Tensor,
    batch: TrainingBatch,
    settings: GABPSettings,
    progress: Progress | None = None,
    cancel: Cancel | None = None,
    val_mask: torch.Tensor | None = None,
):
    """Full-batch training of M networks from their genomes (M, G) on the loss of
    `loss_and_gradient` on `batch`.

    ``adam``: the update of torch.optim.Adam with its defaults (betas 0.9/0.999, eps 1e-8,
    no weight decay, bias-corrected), written out elementwise (the same numbers, without
    torch.optim's slow first-use import of torch._dynamo). ``sgd``: w -= lr * grad.
    Returns (trained genomes (M, G), loss per epoch (M, epochs + 1), entry 0 = the start,
    and with val_mask (M, n) the validation MSE per epoch (M, epochs + 1), else None).
    """
    if settings.bp_optimizer not in ("adam", "sgd"):
        raise ValueError(f"bp_optimizer must be adam or sgd, got {settings.bp_optimizer!r}")
    w = genomes.detach().clone()
    m = torch.zeros_like(w)
    v = torch.zeros_like(w)
    b1, b2 = ADAM_BETAS
    lr = settings.learning_rate
    history, val_history = [], []
    step = max(1, settings.bp_epochs // 100)

    def evaluate(w):
        out = loss_and_gradient(w, batch, val_mask)
        if val_mask is not None:
            val_history.append(out[2])
        return out[0], out[1]

    for epoch in range(settings.bp_epochs):
        check_cancel(cancel, "bp", epoch)
        loss, grad = evaluate(w)
        history.append(loss)
        if settings.bp_optimizer == "sgd":
            w -= lr * grad
        else:
            t = epoch + 1
            m.mul_(b1).add_(grad, alpha=1 - b1)
            v.mul_(b2).addcmul_(grad, grad, value=1 - b2)
            denom = (v.sqrt() / math.sqrt(1 - b2**t)).add_(ADAM_EPS)
            w.addcdiv_(m, denom, value=-lr / (1 - b1**t))
        if progress is not None and ((epoch + 1) % step == 0 or epoch + 1 == settings.bp_epochs):
            progress("bp", epoch + 1, (epoch + 1) / settings.bp_epochs)
    history.append(evaluate(w)[0])
    val = torch.stack(val_history, dim=1) if val_mask is not None else None
    return w, torch.stack(history, dim=1), val


class GABPNetworks:
    """M trained GA-BP networks (cross-validation folds, seeds, or just one)."""

    def __init__(
        self,
        genomes: torch.Tensor,
        x_lo,
        x_hi,
        y_lo,
        y_hi,
        hidden: int,
        ga_history=None,
        bp_history=None,
        bounded: bool = False,
        val_history=None,
        log_inputs: bool = False,
    ):
        self.genomes = genomes.detach()
        self.log_inputs = log_inputs  # x_lo, x_hi are then the bounds of log x
        self.x_lo, self.x_hi = np.asarray(x_lo, float), np.asarray(x_hi, float)
        self.y_lo, self.y_hi = np.asarray(y_lo, float), np.asarray(y_hi, float)  # (M, n_out)
        self.hidden = hidden
        self.bounded = bounded
        self.ga_history = ga_history  # (M, generations + 1) normalised training loss
        self.bp_history = bp_history  # (M, epochs + 1)
        self.val_history = val_history  # (M, epochs + 1) normalised validation MSE, or None

    def predict_all(self, X) -> np.ndarray:
        """(M, n, n_out) physical-unit predictions of every network."""
        Xn = torch.as_tensor(
            _to_pm1(_input_scale(X, self.log_inputs), self.x_lo, self.x_hi),
            dtype=self.genomes.dtype,
        )
        with torch.no_grad():
            out = batched_forward(
                self.genomes[:, None, :], Xn, self.hidden, self.y_lo.shape[-1], self.bounded
            )
            out = out[:, 0].numpy()
        return _from_pm1(out, self.y_lo[:, None, :], self.y_hi[:, None, :])

    def predict(self, X) -> np.ndarray:
        """(n, n_out) predictions of the first network."""
        return self.predict_all(X)[0]


def train_gabp(
    X,
    Y,
    bounds,
    settings: GABPSettings | None = None,
    seed: int = 0,
    masks=None,
    progress: Progress | None = None,
    cancel: Cancel | None = None,
    decay=None,
    val_masks=None,
) -> GABPNetworks:
    """Train M GA-BP networks on (X (n, d) paper units, Y (n, n_out) outputs).

    masks (M, n) of 0/1 selects each network's training samples (default: one network on
    all); decay: the weight decay of each network (scalar or (M,); default none);
    val_masks (M, n): samples whose MSE is recorded at every BP epoch (`val_history`).
    bounds = (lower (4,), upper (4,)) of the inputs. The output layer is
    `settings.gabp_output_layer`. Deterministic for a seed (torch generator; GA in float32,
    BP in float64; set torch's thread count outside).
    """
    settings = settings or GABPSettings()
    X = np.atleast_2d(np.asarray(X, float))
    Y = np.atleast_2d(np.asarray(Y, float))
    masks = np.ones((1, len(X))) if masks is None else np.atleast_2d(np.asarray(masks, float))
    log_x = settings.gabp_input_scale == "log"
    x_lo, x_hi = (_input_scale(b, log_x)[0] for b in bounds)
    big = np.where(masks[:, :, None] > 0, Y[None], np.inf)
    small = np.where(masks[:, :, None] > 0, Y[None], -np.inf)
    y_lo, y_hi = big.min(axis=1), small.max(axis=1)  # (M, n_out)
    span = y_hi - y_lo
    pad = np.where(span > 0, 0.0, np.maximum(1e-6, 1e-6 * np.abs(y_lo)))
    y_lo, y_hi = y_lo - pad, y_hi + pad
    bounded = settings.gabp_output_layer == "bounded"
    dec = None if decay is None else np.broadcast_to(np.asarray(decay, float), (len(masks),))
    gen = torch.Generator().manual_seed(int(seed))
    Xn = _to_pm1(_input_scale(X, log_x), x_lo, x_hi)
    Yn = _to_pm1(Y[None], y_lo[:, None, :], y_hi[:, None, :])
    # GA in float32 (fitness ranking), BP and the final model in float64
    f32, f64 = torch.float32, torch.float64

    def tensors(dtype) -> TrainingBatch:
        """X, Y, masks and the decay as tensors of one stage's precision."""
        x, y, m = (torch.as_tensor(a, dtype=dtype) for a in (Xn, Yn, masks))
        d = None if dec is None else torch.as_tensor(dec.copy(), dtype=dtype)
        return TrainingBatch(x, y, m, settings.hidden_neurons, bounded, d)

    g0, ga_hist = genetic_search(tensors(f32), settings, gen, progress, cancel)
    v = None if val_masks is None else torch.as_tensor(np.atleast_2d(val_masks), dtype=f64)
    w, bp_hist, val_hist = backpropagate(g0.to(f64), tensors(f64), settings, progress, cancel, v)
    return GABPNetworks(
        w,
        x_lo,
        x_hi,
        y_lo,
        y_hi,
        settings.hidden_neurons,
        ga_hist.numpy(),
        bp_hist.numpy(),
        bounded,
        None if val_hist is None else val_hist.numpy(),
        log_x,
    )
