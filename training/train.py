"""The training loop (adversarial cycle training with the skeleton-specific losses of Eq. 6).

``python -m training train --config training/configs/cpu.json [--out training/runs/<name>] [--data DIR]
[--steps N] [--resume [CKPT]] [--threads N] [--force]``; multi-GPU: ``torchrun --nproc_per_node=K -m training
train ...`` (DistributedDataParallel, env RANK / WORLD_SIZE / LOCAL_RANK; the config's batch size is the global
batch, split over the ranks).

One step, per batch of windows (see ``training/data.py``):
  A -> B: x_A (p, q, r of the source window with its context, s of the target) -> G -> q^B, r^B (window frames)
  B -> A: FK of q^B on s^B -> x_B (edge-padded like inference) with s = s^A -> G -> q^A', r^A'
  generator loss ``L_c + 10 L_t + 10 L_h + 1 L_a + 0.1 L_r + 1 L_o`` (weights from the config), Adam step;
  discriminator (LSGAN): real = A's window on its own skeleton, fake = B where B != A, Adam step; its inputs
  (Eq. 11, 12, 18 and bone lengths) are edge-padded by its receptive field so that every frame is scored.
  Project additions (issue 11): the root length scale ``model.root_norm`` (features.py), the contact losses
  (``loss.weights.contact_velocity / contact_height / penetration``, losses.py), the self-contact losses (issue
  19: ``loss.weights.self_penetration / hand_contact``, losses.py; logged also when their weight is 0) and the balancing options of
  the adversarial game in ``adversarial``: ``real_label`` (one-sided label smoothing), ``disc_every`` (a
  discriminator step every k generator steps), ``r1_gamma`` (R1 penalty on real inputs), and
  ``model.disc_spectral_norm``; ``optim.disc_lr`` slows the discriminator.
Outputs in ``--out``: ``checkpoint.pt`` (every ``checkpoint_every`` steps, at the end, on SIGINT/SIGTERM),
``log.jsonl`` (one line per step with every loss term; validation lines have ``"split": "val"``),
``losses.png`` (written at each checkpoint), ``config.json`` (resolved config), ``split.json``.
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import torch

from .data import DEFAULT_DATA_CONFIG, MotionDataset
from .contract import PARENTS
from .features import (
    build_features,
    clip_limits,
    edge_pad,
    features_from_positions,
    normalise,
    reference_offsets,
    split_outputs,
    with_target,
)
from .geometry.fk import forward_kinematics
from .geometry.height import height, root_scale
from .geometry.quaternion import qnormalize
from .losses import (
    DEFAULT_WEIGHTS,
    LOSS_TERMS,
    adversarial_loss,
    contact_losses,
    cycle_loss,
    disc_features,
    distance_scale,
    height_loss,
    lsgan_discriminator_loss,
    lsgan_generator_loss,
    motion_distance,
    orientation_loss,
    quat_norm_loss,
    SELF_CONTACT_TERMS,
    self_contact_losses,
    twist_loss,
)
from .model import build_discriminator, build_generator
from .plots import plot_losses

__all__ = ["DEFAULT_CONFIG", "load_config", "Trainer", "main_train"]

#: Logged besides the loss terms: ``adv_gen`` (the LSGAN generator loss over the B != A pairs), ``disc`` (the
#: discriminator loss), ``d_real`` / ``d_fake`` (mean discriminator scores), ``r1``.
LOG_DIGITS = 5

DEFAULT_CONFIG: dict = {
    "name": "default",
    "seed": 1234,
    "fps": 30,
    "device": "auto",
    "model": {
        "width": 1024,
        "dropout": 0.1,
        "leaky_slope": 0.2,
        "causal": False,
        "input_skip": False,
        "self_reference": False,
        "disc_width": 256,
        "disc_receptive_field": 31,
        "disc_dropout": 0.1,
        "disc_spectral_norm": False,
        "root_norm": "height",
    },
    "data": copy.deepcopy(DEFAULT_DATA_CONFIG),
    "loss": {
        "weights": dict(DEFAULT_WEIGHTS),
        "alpha_deg": 100.0,
        "lambda_g": 5.0,
        "smooth_l1_beta": 1.0,
        "velocity_per_second": True,
        "distance": "normalised",
    },
    "optim": {"lr": 1e-4, "betas": [0.5, 0.999], "disc_lr": 1e-4, "grad_clip": 0.0},
    "adversarial": {"real_label": 1.0, "disc_every": 1, "r1_gamma": 0.0},
    "train": {
        "batch_size": 128,
        "steps": 100000,
        "checkpoint_every": 1000,
        "val_every": 500,
        "bf16": False,
        "norm_items": 512,
        "progress": True,
    },
}


def _deep_merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if k.startswith("$"):
            continue
        if isinstance(v, dict) and isinstance(out.get(k), dict) and k != "split":
            out[k] = _deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _read_config(path: str, seen: tuple = ()) -> dict:
    """A config file with its ``"extends"`` chain resolved (a path relative to the file: that config first,
    this one merged over it)."""
    p = Path(path).resolve()
    if p in seen:
        raise ValueError(f"{path}: 'extends' loops back to itself")
    with open(p, "r", encoding="utf-8") as f:
        try:
            doc = json.load(f)
        except json.JSONDecodeError as e:
            raise ValueError(f"{path}: not valid JSON ({e})") from e
    base = doc.pop("extends", None)
    if base is None:
        return doc
    return _deep_merge(_read_config(str(p.parent / base), seen + (p,)), doc)


def load_config(path: str | None = None, overrides: dict | None = None) -> dict:
    """DEFAULT_CONFIG merged with the JSON file at ``path`` (keys starting with "$" are comments; ``"extends":
    "other.json"`` merges the file over that config)."""
    cfg = copy.deepcopy(DEFAULT_CONFIG)
    if path:
        cfg = _deep_merge(cfg, _read_config(path))
    if overrides:
        cfg = _deep_merge(cfg, overrides)
    return cfg


def _git_sha() -> str | None:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=Path(__file__).resolve().parent, capture_output=True, text=True, timeout=5
        )
        sha = out.stdout.strip()
        return sha if out.returncode == 0 and sha else None
    except Exception:
        return None


class Trainer:
    """Owns the models, optimisers, data and RNG. ``run()`` trains up to ``config.train.steps``."""

    def __init__(self, config: dict, data_dir: str, out_dir: str, device: str | None = None, log_to_file: bool = True):
        self.cfg = config
        self.out = Path(out_dir)
        self.data_dir = data_dir
        self.log_to_file = log_to_file
        # --- distributed
        self.world = int(os.environ.get("WORLD_SIZE", "1"))
        self.rank = int(os.environ.get("RANK", "0"))
        self.local_rank = int(os.environ.get("LOCAL_RANK", "0"))
        self.distributed = self.world > 1
        dev = device or config.get("device", "auto")
        if dev == "auto":
            dev = "cuda" if torch.cuda.is_available() else "cpu"
        if dev == "cuda" and self.distributed:
            dev = f"cuda:{self.local_rank}"
            torch.cuda.set_device(self.local_rank)
        self.device = torch.device(dev)
        if self.distributed and not torch.distributed.is_initialized():
            torch.distributed.init_process_group(backend="nccl" if self.device.type == "cuda" else "gloo")
        self.is_main = self.rank == 0
        seed = int(config["seed"])
        random.seed(seed)
        np.random.seed(seed)
        torch.manual_seed(seed)  # same initial weights on every rank
        # --- models
        self.G = build_generator(config).to(self.device)
        self.D = build_discriminator(config).to(self.device)
        if self.distributed and self.device.type == "cuda":
            self.G = torch.nn.SyncBatchNorm.convert_sync_batchnorm(self.G)
            self.D = torch.nn.SyncBatchNorm.convert_sync_batchnorm(self.D)
        o = config["optim"]
        self.opt_g = torch.optim.Adam(self.G.parameters(), lr=float(o["lr"]), betas=tuple(o["betas"]))
        self.opt_d = torch.optim.Adam(self.D.parameters(), lr=float(o.get("disc_lr", o["lr"])), betas=tuple(o["betas"]))
        if self.distributed:
            ids = [self.device.index] if self.device.type == "cuda" else None
            self.G_train = torch.nn.parallel.DistributedDataParallel(self.G, device_ids=ids)
            self.D_train = torch.nn.parallel.DistributedDataParallel(self.D, device_ids=ids)
        else:
            self.G_train, self.D_train = self.G, self.D
        # --- data
        pl, pr = self.G.pad_left, self.G.pad_right
        self.data = MotionDataset(data_dir, config["data"], pl, pr, fps=float(config["fps"]), split="train")
        try:
            self.val_data = MotionDataset(
                None, config["data"], pl, pr, fps=float(config["fps"]), split="val", clips=self.data.clips
            )
            if not self.val_data.segments:
                self.val_data = None
        except ValueError:
            self.val_data = None
        t = config["train"]
        self.batch_size = max(1, int(t["batch_size"]) // self.world)
        self.rng = np.random.default_rng([seed, self.rank])
        self.step = 0
        self.val_batches: list[dict] | None = None
        self.stop_requested = False
        self.autocast = bool(t.get("bf16", False))
        self.per_second = float(config["fps"]) if config["loss"].get("velocity_per_second", True) else 1.0
        self.root_norm = str(config["model"].get("root_norm", "height"))
        root_scale(torch.ones(1, 22, 3), self.root_norm)  # an unknown name fails here, before any step
        self.fps = float(config["fps"])
        self._t0 = time.time()

    # ------------------------------------------------------------------------------------------ normalisation
    @torch.no_grad()
    def compute_normalisation(self) -> None:
        """Mean/std per input channel over ``train.norm_items`` augmented training items (own RNG)."""
        n = int(self.cfg["train"].get("norm_items", 512))
        rng = np.random.default_rng([int(self.cfg["seed"]), 7919])
        feats = []
        left = n
        while left > 0:
            b = min(64, left)
            batch = self.data.sample_batch(b, rng)
            x = build_features(
                batch["rotations"], batch["root"], batch["offsets_a"], batch["offsets_b"], batch["origin"], self.root_norm
            )
            feats.append(x.reshape(-1, x.shape[-1]))
            left -= b
        from .features import compute_normalisation

        mean, std = compute_normalisation(torch.cat(feats))
        self.G.set_normalisation(mean.to(self.device), std.to(self.device))

    # ------------------------------------------------------------------------------------------------ losses
    def _net(self, net, x, *more):
        if self.autocast:
            with torch.autocast(device_type=self.device.type, dtype=torch.bfloat16):
                return net(x, *more).float()
        return net(x, *more)

    def _gen(self, generator, x, off_src, off_tgt, pad: bool = False):
        """The generator on un-normalised features ``x`` ``(B, T, 223)`` of a source with offsets ``off_src``
        for a target ``off_tgt`` (both ``(B, J, 3)``), edge-padded first when ``pad``; self-referenced
        (``model.self_reference``) with the reference target ``reference_offsets(off_src, off_tgt)``."""
        mean, std = self.G.in_mean, self.G.in_std
        clip = torch.as_tensor(clip_limits(), dtype=std.dtype, device=std.device)
        pl, pr = (self.G.pad_left, self.G.pad_right) if pad else (0, 0)
        xn = normalise(edge_pad(x, pl, pr), mean, std, clip)
        if not self.G.self_reference:
            return self._net(generator, xn)
        x_ref = with_target(x, reference_offsets(off_src, off_tgt, self.root_norm))
        return self._net(generator, xn, normalise(edge_pad(x_ref, pl, pr), mean, std, clip))

    def forward_losses(self, batch: dict, generator, discriminator) -> dict:
        """Both generator passes and every loss term. Returns a dict with ``total``, each term (scalars), and
        what the discriminator step needs: ``real_feats`` (A), ``fake_feats`` (B, every pair) and ``fake_mask``
        (the pairs with B != A, the only fakes that count)."""
        dev = self.device
        rot = batch["rotations"].to(dev)
        root = batch["root"].to(dev)
        origin = batch["origin"].to(dev)
        off_a = batch["offsets_a"].to(dev)
        off_b = batch["offsets_b"].to(dev)
        same = batch["same"].to(dev)
        pl, pr = self.G.pad_left, self.G.pad_right
        W = rot.shape[1] - pl - pr
        std = self.G.in_std
        lc = self.cfg["loss"]
        beta = float(lc.get("smooth_l1_beta", 1.0))

        # source window (the frames with outputs) on A
        rot_a = rot[:, pl : pl + W]
        root_a = root[:, pl : pl + W]
        h_a = height(off_a)
        rn = self.root_norm
        l_a, l_b = root_scale(off_a, rn), root_scale(off_b, rn)  # root length scales L (cm)
        pos_a, _ = forward_kinematics(PARENTS, off_a, rot_a, root_a)
        r_a = (root_a - origin[:, None]) / l_a[:, None, None]

        # A -> B
        x_a = build_features(rot, root, off_a, off_b, origin, rn)
        y_b = self._gen(generator, x_a, off_a, off_b)
        qb_raw, r_b = split_outputs(y_b)
        q_b = qnormalize(qb_raw)
        root_b = r_b * l_b[:, None, None] + origin[:, None]
        pos_b, _ = forward_kinematics(PARENTS, off_b, q_b, root_b)

        # B -> A' (B's window edge-padded, as at inference)
        s_a = off_a.clone()
        s_a[:, 0] = 0.0
        x_b = features_from_positions(pos_b, q_b, root_b, l_b, s_a, origin)
        y_c = self._gen(generator, x_b, off_b, off_a, pad=True)
        qc_raw, r_c = split_outputs(y_c)
        q_c = qnormalize(qc_raw)
        root_c = r_c * l_a[:, None, None] + origin[:, None]
        pos_c, _ = forward_kinematics(PARENTS, off_a, q_c, root_c)

        scale = distance_scale(std) if lc.get("distance", "normalised") == "normalised" else None
        out: dict = {}
        out["cycle"] = cycle_loss(pos_a, rot_a, r_a, pos_c, q_c, r_c, h_a, scale)
        out["twist"] = twist_loss([q_b, q_c], float(lc.get("alpha_deg", 100.0)))
        out["height"] = height_loss(
            pos_a, off_a, pos_b, off_b, float(lc.get("lambda_g", 5.0)), self.per_second, beta, rn
        )
        contacts = batch["contacts"].to(dev)[:, pl : pl + W]
        out.update(contact_losses(pos_a, off_a, pos_b, off_b, contacts, batch["floor"].to(dev), self.per_second))
        # self-contact (issue 19): with both weights 0 the terms are still logged, without a graph
        w_sc = lc.get("weights", DEFAULT_WEIGHTS)
        with contextlib.nullcontext() if any(float(w_sc.get(k, 0.0)) > 0 for k in SELF_CONTACT_TERMS) else torch.no_grad():
            out.update(self_contact_losses(pos_a, off_a, pos_b, off_b))
        fake_feats = disc_features(pos_b, off_b, self.per_second, rn)
        scores = self._disc(discriminator, fake_feats)
        adv = lsgan_generator_loss(scores)
        diff = ~same
        out["adv_gen"] = (adv * diff).sum() / diff.sum().clamp_min(1) if bool(diff.any()) else adv.mean() * 0
        recon = motion_distance(pos_a, rot_a, r_a, pos_b, q_b, r_b, h_a, scale)
        out["adversarial"] = adversarial_loss(adv, recon, same)
        out["quat_norm"] = quat_norm_loss([qb_raw, qc_raw])
        out["orientation"] = orientation_loss(rot_a[..., 0, :], q_b[..., 0, :], beta)
        w = lc.get("weights", DEFAULT_WEIGHTS)
        out["total"] = sum(float(w.get(k, 0.0)) * out[k] for k in LOSS_TERMS)
        out["real_feats"] = disc_features(pos_a, off_a, self.per_second, rn)
        out["fake_feats"] = fake_feats
        out["fake_mask"] = ~same
        return out

    def _disc(self, disc, feats):
        """Per-frame scores ``[B, T']`` for features ``[B, T', 43]``: the input is edge-padded by the
        discriminator's receptive field so that every frame is scored (also when T' < rf, ablation A4)."""
        return self._net(disc, edge_pad(feats, self.D.pad_left, self.D.pad_right))

    def _disc_loss(self, disc, real, fake, fake_mask, r1: bool = False):
        """LSGAN discriminator loss (real target ``adversarial.real_label``) -> (loss, stats); every fake goes
        through the network (constant shapes: bf16 kernels on the CPU are very slow for some shapes) but only
        the B != A fakes count. With ``r1`` and ``adversarial.r1_gamma > 0`` the R1 penalty
        ``gamma / 2 * E |grad_x D(x_real)|^2`` is added (stats ``r1``)."""
        a = self.cfg.get("adversarial", {})
        gamma = float(a.get("r1_gamma", 0.0) or 0.0)
        n = real.shape[0]
        x = torch.cat((real, fake), 0)
        if r1 and gamma > 0:
            x = x.detach().requires_grad_(True)
        scores = self._disc(disc, x)
        loss = lsgan_discriminator_loss(scores[:n], scores[n:], fake_mask, float(a.get("real_label", 1.0)))
        m = fake_mask.to(scores.dtype)
        stats = {
            "d_real": scores[:n].mean().detach(),
            "d_fake": ((scores[n:].mean(-1) * m).sum() / m.sum().clamp_min(1.0)).detach(),
        }
        if r1 and gamma > 0:
            (g,) = torch.autograd.grad(scores[:n].sum(), x, create_graph=True)
            pen = g[:n].pow(2).sum((1, 2)).mean()
            loss = loss + 0.5 * gamma * pen
            stats["r1"] = pen.detach()
        return loss, stats

    # --------------------------------------------------------------------------------------------------- step
    def train_step(self, batch: dict) -> dict:
        """One generator step and (every ``adversarial.disc_every`` steps) one discriminator step on ``batch``
        (``MotionDataset.sample_batch``); returns the log record (every loss term, ``disc`` and the scores)."""
        self.G_train.train()
        self.D.train()
        clip = float(self.cfg["optim"].get("grad_clip", 0.0) or 0.0)
        # generator step (discriminator frozen; its raw module is used so DDP's reducer is not involved)
        for p in self.D.parameters():
            p.requires_grad_(False)
        out = self.forward_losses(batch, self.G_train, self.D)
        self.opt_g.zero_grad(set_to_none=True)
        out["total"].backward()
        if clip > 0:
            torch.nn.utils.clip_grad_norm_(self.G.parameters(), clip)
        self.opt_g.step()
        for p in self.D.parameters():
            p.requires_grad_(True)
        # discriminator step (every ``adversarial.disc_every`` generator steps; its loss is logged every step)
        self.D_train.train()
        every = max(1, int(self.cfg.get("adversarial", {}).get("disc_every", 1)))
        update = self.step % every == 0
        with torch.enable_grad() if update else torch.no_grad():
            d_loss, stats = self._disc_loss(
                self.D_train, out["real_feats"].detach(), out["fake_feats"].detach(), out["fake_mask"], r1=update
            )
        if update:
            self.opt_d.zero_grad(set_to_none=True)
            d_loss.backward()
            if clip > 0:
                torch.nn.utils.clip_grad_norm_(self.D.parameters(), clip)
            self.opt_d.step()
        self.step += 1
        rec = {k: _r(out[k]) for k in LOSS_TERMS + ["total", "adv_gen"]}
        rec["disc"] = _r(d_loss)
        rec.update({k: _r(v) for k, v in stats.items()})
        return rec

    @torch.no_grad()
    def validate(self) -> dict | None:
        """Every loss term averaged over the fixed validation batches (None without validation data)."""
        if self.val_data is None:
            return None
        if self.val_batches is None:
            n = int(self.cfg["data"].get("val_items", 64))
            self.val_batches = self.val_data.fixed_batches(n, min(self.batch_size, 64), int(self.cfg["seed"]) + 1)
        self.G.eval()
        self.D.eval()
        sums: dict[str, float] = {}
        count = 0
        for b in self.val_batches:
            out = self.forward_losses(b, self.G, self.D)
            d, stats = self._disc_loss(self.D, out["real_feats"], out["fake_feats"], out["fake_mask"])
            n = b["rotations"].shape[0]
            vals = {k: float(out[k]) for k in LOSS_TERMS + ["total", "adv_gen"]}
            vals.update({"disc": float(d), **{k: float(v) for k, v in stats.items()}})
            for k, v in vals.items():
                sums[k] = sums.get(k, 0.0) + v * n
            count += n
        self.G.train()
        self.D.train()
        return {k: _r(v / max(count, 1)) for k, v in sums.items()}

    # ------------------------------------------------------------------------------------------- checkpoints
    def state_dict(self) -> dict:
        """The checkpoint: weights, optimiser states, config, input normalisation ``(223,)``, every RNG state."""
        rng = {
            "torch": torch.get_rng_state(),
            "numpy_data": self.rng.bit_generator.state,
            "python": random.getstate(),
            "numpy_global": np.random.get_state(),
        }
        if torch.cuda.is_available():
            rng["cuda"] = torch.cuda.get_rng_state_all()
        return {
            "format": "tdcn-retarget-checkpoint",
            "step": self.step,
            "generator": self.G.state_dict(),
            "discriminator": self.D.state_dict(),
            "opt_g": self.opt_g.state_dict(),
            "opt_d": self.opt_d.state_dict(),
            "config": self.cfg,
            "normalisation": {"mean": self.G.in_mean.cpu().tolist(), "std": self.G.in_std.cpu().tolist()},
            "rng": rng,
            "world_size": self.world,
            "code_version": _git_sha(),
            "data_dir": str(self.data_dir),
            "time": time.time(),
        }

    def save_checkpoint(self, path: str | Path | None = None) -> Path | None:
        """Write the checkpoint atomically (default ``<out>/checkpoint.pt``) and redraw losses.png; rank 0 only."""
        if not self.is_main:
            return None
        path = Path(path) if path else self.out / "checkpoint.pt"
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(path.suffix + ".tmp")
        torch.save(self.state_dict(), tmp)
        os.replace(tmp, path)
        if self.log_to_file and (self.out / "log.jsonl").exists():
            try:
                plot_losses(self.out / "log.jsonl", self.out / "losses.png")
            except Exception as e:  # plotting must never stop training
                print(f"[train] loss plot failed: {e}", file=sys.stderr)
        return path

    def load_checkpoint(self, path: str | Path) -> None:
        """Restore weights, optimisers, step and RNG states from a checkpoint (``--resume``)."""
        ck = torch.load(str(path), map_location=self.device, weights_only=False)
        self.G.load_state_dict(ck["generator"])
        self.D.load_state_dict(ck["discriminator"])
        self.opt_g.load_state_dict(ck["opt_g"])
        self.opt_d.load_state_dict(ck["opt_d"])
        self.step = int(ck["step"])
        rng = ck["rng"]
        torch.set_rng_state(rng["torch"].cpu())
        if "cuda" in rng and torch.cuda.is_available():
            try:
                torch.cuda.set_rng_state_all(rng["cuda"])
            except Exception:
                pass
        random.setstate(rng["python"])
        np.random.set_state(rng["numpy_global"])
        if self.rank == 0 and int(ck.get("world_size", 1)) == self.world:
            self.rng.bit_generator.state = rng["numpy_data"]
        else:  # other ranks (or another world size): a fresh stream derived from the step
            self.rng = np.random.default_rng([int(self.cfg["seed"]), self.rank, self.step])

    # --------------------------------------------------------------------------------------------------- loop
    def _log(self, rec: dict) -> None:
        if self.is_main and self.log_to_file:
            with open(self.out / "log.jsonl", "a", encoding="utf-8") as f:
                f.write(json.dumps(rec) + "\n")

    def _truncate_log(self) -> None:
        """On resume, drop log lines written after the checkpoint's step."""
        p = self.out / "log.jsonl"
        if not (self.is_main and p.exists()):
            return
        keep = []
        with open(p, "r", encoding="utf-8") as f:
            for line in f:
                try:
                    if int(json.loads(line).get("step", 0)) <= self.step:
                        keep.append(line)
                except (ValueError, json.JSONDecodeError):
                    pass
        with open(p, "w", encoding="utf-8") as f:
            f.writelines(keep)

    def _install_signals(self):
        def handler(signum, frame):
            if self.stop_requested:  # second signal: stop now
                raise KeyboardInterrupt
            self.stop_requested = True
            if self.is_main:
                print(f"\n[train] signal {signum}: checkpoint after this step", file=sys.stderr)

        old = {}
        for s in (signal.SIGINT, signal.SIGTERM):
            try:
                old[s] = signal.signal(s, handler)
            except ValueError:  # not the main thread
                pass
        return old

    def _should_stop(self) -> bool:
        flag = self.stop_requested
        if self.distributed:
            t = torch.tensor([1.0 if flag else 0.0], device=self.device)
            torch.distributed.all_reduce(t)
            flag = bool(t.item() > 0)
        return flag

    def run(self, steps: int | None = None, snapshots: tuple[int, ...] = ()) -> dict:
        """Train to ``steps`` (default ``train.steps``); at each step in ``snapshots`` also keep a copy
        ``checkpoint-<step>.pt`` (for comparisons at matched steps: ablations, budgets)."""
        t = self.cfg["train"]
        total = int(steps if steps is not None else t["steps"])
        ck_every = int(t.get("checkpoint_every", 1000))
        keep_at = set(int(s) for s in snapshots)
        val_every = int(t.get("val_every", 0) or 0)
        old = self._install_signals()
        bar = None
        if self.is_main and t.get("progress", True):
            from tqdm import tqdm

            bar = tqdm(total=total, initial=self.step, desc=self.cfg.get("name", "train"), dynamic_ncols=True)
        last: dict = {}
        try:
            while self.step < total:
                batch = self.data.sample_batch(self.batch_size, self.rng)
                t0 = time.time()
                rec = self.train_step(batch)
                rec.update({"step": self.step, "split": "train", "sec": round(time.time() - t0, 3)})
                self._log(rec)
                last = rec
                if bar is not None:
                    bar.update(1)
                    if self.step % 10 == 0 or self.step == total:
                        bar.set_postfix(loss=f"{rec['total']:.4f}", cyc=f"{rec['cycle']:.4f}", d=f"{rec['disc']:.3f}")
                if val_every and self.step % val_every == 0:
                    v = self.validate()
                    if v is not None:
                        v.update({"step": self.step, "split": "val"})
                        self._log(v)
                if self._should_stop():
                    break
                if ck_every and self.step % ck_every == 0:
                    self.save_checkpoint()
                if self.step in keep_at:
                    self.save_checkpoint(self.out / f"checkpoint-{self.step}.pt")
            self.save_checkpoint()
        finally:
            if bar is not None:
                bar.close()
            for s, h in old.items():
                signal.signal(s, h)
        return last


def _r(v) -> float:
    """A logged value, rounded to ``LOG_DIGITS`` significant digits (log.jsonl is committed with a model)."""
    x = float(v.detach()) if isinstance(v, torch.Tensor) else float(v)
    return float(f"{x:.{LOG_DIGITS}g}")


# ------------------------------------------------------------------------------------------------------ CLI


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m training train", description="Train the TDCN retargeting model.")
    p.add_argument("--config", default="training/configs/cpu.json", help="config JSON (merged over the defaults)")
    p.add_argument("--data", default="training/data/prepared", help="directory of prepared *.npz clips")
    p.add_argument("--out", default=None, help="run directory (default training/runs/<config name>)")
    p.add_argument("--steps", type=int, default=None, help="total steps (overrides train.steps)")
    p.add_argument(
        "--resume", nargs="?", const=True, default=False,
        help="resume from --out/checkpoint.pt (or the given checkpoint); starts fresh if there is none",
    )  # fmt: skip
    p.add_argument("--force", action="store_true", help="start fresh even if --out already has a checkpoint")
    p.add_argument(
        "--snapshots", default="",
        help="comma-separated steps at which to keep a copy checkpoint-<step>.pt beside checkpoint.pt",
    )  # fmt: skip
    p.add_argument("--device", default=None, help="auto | cpu | cuda (default: the config's)")
    p.add_argument("--threads", type=int, default=None, help="torch CPU threads")
    p.add_argument("--bf16", dest="bf16", action="store_true", default=None, help="bf16 autocast")
    p.add_argument("--no-bf16", dest="bf16", action="store_false")
    return p


def main_train(argv: list[str] | None = None) -> int:
    """``python -m training train``; returns the exit status."""
    args = _parser().parse_args(argv)
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    try:
        snapshots = tuple(int(x) for x in args.snapshots.split(",") if x.strip())
    except ValueError:
        print(f"[train] --snapshots: expected comma-separated step numbers, got {args.snapshots!r}", file=sys.stderr)
        return 2

    cfg = load_config(args.config)
    overrides: dict = {"train": {}}
    if args.steps is not None:
        overrides["train"]["steps"] = int(args.steps)
    if args.bf16 is not None:
        overrides["train"]["bf16"] = bool(args.bf16)
    cfg = _deep_merge(cfg, overrides)
    threads = args.threads or cfg["train"].get("threads")
    if threads:  # the config may pin the thread count (cpu.json: one core per run, two runs side by side)
        torch.set_num_threads(int(threads))
    out = Path(args.out or os.path.join("training", "runs", cfg.get("name", "run")))
    ckpt = out / "checkpoint.pt"
    resume_path = None
    if args.resume:
        resume_path = Path(args.resume) if isinstance(args.resume, str) else ckpt
        if not resume_path.exists():
            print(f"[train] no checkpoint at {resume_path}: starting fresh", file=sys.stderr)
            resume_path = None
    elif ckpt.exists() and not args.force:
        print(f"[train] {ckpt} exists: use --resume to continue or --force to start over", file=sys.stderr)
        return 2
    if resume_path is not None:  # the run's own config wins over --config; --steps / --bf16 still apply
        saved = torch.load(str(resume_path), map_location="cpu", weights_only=False)["config"]
        cfg = _deep_merge(saved, overrides)
    trainer = Trainer(cfg, args.data, str(out), device=args.device)
    if trainer.is_main:
        out.mkdir(parents=True, exist_ok=True)
    if resume_path is not None:
        trainer.load_checkpoint(resume_path)
        trainer._truncate_log()
        if trainer.is_main:
            print(f"[train] resumed from {resume_path} at step {trainer.step}", file=sys.stderr)
    else:
        trainer.compute_normalisation()
        if trainer.is_main and (out / "log.jsonl").exists():
            (out / "log.jsonl").unlink()
    if trainer.is_main:
        with open(out / "config.json", "w", encoding="utf-8") as f:
            json.dump(cfg, f, indent=2)
        with open(out / "split.json", "w", encoding="utf-8") as f:
            json.dump(trainer.data.describe(), f, indent=2)
        print(
            f"[train] device {trainer.device}, world {trainer.world}, batch {trainer.batch_size}/rank, "
            f"bf16 {trainer.autocast}, threads {torch.get_num_threads()}, train frames {len(trainer.data)}, "
            f"val {'yes' if trainer.val_data else 'no'}",
            file=sys.stderr,
        )
    last = trainer.run(snapshots=snapshots)
    if trainer.is_main:
        print(f"[train] done at step {trainer.step}: " + json.dumps({k: round(v, 5) for k, v in last.items() if isinstance(v, float)}), file=sys.stderr)
    if trainer.distributed:
        torch.distributed.barrier()
        torch.distributed.destroy_process_group()
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main_train())
