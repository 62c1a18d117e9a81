"""Data-parallel training through ``torch.distributed`` (launched by ``torchrun``).

``torchrun --nproc-per-node 2 -m flows.train ...`` sets ``WORLD_SIZE``/``RANK``/
``LOCAL_RANK``; each process then trains on its share of every global batch (gloo on CPU,
NCCL on GPUs). Without those variables everything runs in one process.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import torch
import torch.distributed as dist


@dataclass(frozen=True)
class World:
    rank: int = 0
    size: int = 1
    local_rank: int = 0

    @property
    def is_main(self) -> bool:
        return self.rank == 0

    @property
    def distributed(self) -> bool:
        return self.size > 1


def world_of_env() -> World:
    """The process's place in a torchrun launch (rank 0 of 1 otherwise), without joining a group."""
    return World(int(os.environ.get("RANK", "0")), int(os.environ.get("WORLD_SIZE", "1")),
                 int(os.environ.get("LOCAL_RANK", "0")))


def init_world(device: torch.device) -> World:
    """Join the process group when launched by torchrun; a single-process world otherwise."""
    world = world_of_env()
    if not world.distributed:
        return World()
    if not dist.is_initialized():
        dist.init_process_group(backend="nccl" if device.type == "cuda" else "gloo")
    return World(dist.get_rank(), dist.get_world_size(), world.local_rank)


def local_device(world: World, device: torch.device) -> torch.device:
    """One GPU per process on a multi-GPU machine."""
    if device.type == "cuda" and world.distributed:
        torch.cuda.set_device(world.local_rank)
        return torch.device("cuda", world.local_rank)
    return device


def mean_over_world(values: dict[str, float], world: World, device: torch.device) -> dict[str, float]:
    """Average scalars over the processes (identity in one process)."""
    if not world.distributed or not values:
        return values
    keys = sorted(values)
    t = torch.tensor([values[k] for k in keys], dtype=torch.float64, device=device)
    dist.all_reduce(t)
    return dict(zip(keys, (t / world.size).tolist(), strict=True))


def average_buffers(model: torch.nn.Module, world: World) -> None:
    """Average floating-point buffers (norm running statistics) over the processes."""
    if not world.distributed:
        return
    for buf in model.buffers():
        if buf.is_floating_point():
            dist.all_reduce(buf)
            buf /= world.size


def barrier(world: World) -> None:
    if world.distributed:
        dist.barrier()


def close_world(world: World) -> None:
    if world.distributed and dist.is_initialized():
        dist.destroy_process_group()
