"""Trains a tiny network a few steps on a bingrasp dataset (a pipeline check, not a model).
    PYTHONPATH=python python3 examples/train_tiny.py out/demo [--steps 20] [--split all]"""
import argparse

import torch
from torch.utils.data import DataLoader

from bingrasp.torch import IGNORE_INDEX, GraspDataset, collate

ap = argparse.ArgumentParser()
ap.add_argument("dataset"), ap.add_argument("--steps", type=int, default=20)
ap.add_argument("--split", default="all"), ap.add_argument("--workers", type=int, default=2)
args = ap.parse_args()
torch.manual_seed(0)
loader = DataLoader(GraspDataset(args.dataset, split=args.split), batch_size=2, shuffle=True,
                    num_workers=args.workers, collate_fn=collate, persistent_workers=True)
# RGB-D in; 3 suction + 3 finger classes (success, failure, background) + 12 angle bins out.
net = torch.nn.Sequential(torch.nn.Conv2d(4, 16, 3, padding=1), torch.nn.ReLU(),
                          torch.nn.Conv2d(16, 3 + 3 + 12, 3, padding=1))
opt = torch.optim.Adam(net.parameters(), lr=1e-2)
ce = torch.nn.CrossEntropyLoss(ignore_index=IGNORE_INDEX)
batch = next(iter(loader))  # one fixed batch: the loss must fall as the net fits it
for step in range(args.steps):
    out = net(torch.cat([batch["rgb"], batch["depth"]], 1))
    angle_mask = batch["finger_valid"].unsqueeze(1).float()
    angle_loss = (torch.nn.functional.binary_cross_entropy_with_logits(
        out[:, 6:], batch["angles"], reduction="none") * angle_mask).mean()
    loss = ce(out[:, :3], batch["suction"]) + ce(out[:, 3:6], batch["finger"]) + angle_loss
    opt.zero_grad(), loss.backward(), opt.step()
    print("step %d loss %.5f" % (step, loss.item()))
