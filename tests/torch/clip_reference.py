"""Reference CLIP text-tower outputs computed by Debian's python3-torch, for tests/torch/clip_test.cpp.

Usage: clip_reference.py OUT_DIR WIDTH LAYERS HEADS
Writes OUT_DIR/weights.pt (a small random state dict with OpenAI's key names, saved by torch.save)
and, for the token ids in OUT_DIR/ids.npy, OUT_DIR/reference.npy: the final token states computed
with torch.nn.MultiheadAttention and a causal mask, as OpenAI's model does.
"""
import sys

import numpy as np
import torch

out, width, layers, heads = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
torch.manual_seed(0)
context, vocab = 77, 49408
sd = {"token_embedding.weight": torch.randn(vocab, width) * 0.02,
      "positional_embedding": torch.randn(context, width) * 0.01,
      "text_projection": torch.randn(width, width),
      "ln_final.weight": 1 + 0.1 * torch.randn(width), "ln_final.bias": 0.1 * torch.randn(width)}
for l in range(layers):
    p = f"transformer.resblocks.{l}."
    sd[p + "ln_1.weight"] = 1 + 0.1 * torch.randn(width)
    sd[p + "ln_1.bias"] = 0.1 * torch.randn(width)
    sd[p + "attn.in_proj_weight"] = torch.randn(3 * width, width) / width ** 0.5
    sd[p + "attn.in_proj_bias"] = 0.1 * torch.randn(3 * width)
    sd[p + "attn.out_proj.weight"] = torch.randn(width, width) / width ** 0.5
    sd[p + "attn.out_proj.bias"] = 0.1 * torch.randn(width)
    sd[p + "ln_2.weight"] = 1 + 0.1 * torch.randn(width)
    sd[p + "ln_2.bias"] = 0.1 * torch.randn(width)
    sd[p + "mlp.c_fc.weight"] = torch.randn(4 * width, width) / width ** 0.5
    sd[p + "mlp.c_fc.bias"] = 0.1 * torch.randn(4 * width)
    sd[p + "mlp.c_proj.weight"] = torch.randn(width, 4 * width) / (4 * width) ** 0.5
    sd[p + "mlp.c_proj.bias"] = 0.1 * torch.randn(width)
torch.save(sd, out + "/weights.pt")

ids = torch.from_numpy(np.load(out + "/ids.npy")).long()
with torch.no_grad():
    x = sd["token_embedding.weight"][ids] + sd["positional_embedding"]
    mask = torch.full((context, context), float("-inf")).triu(1)
    for l in range(layers):
        p = f"transformer.resblocks.{l}."
        attn = torch.nn.MultiheadAttention(width, heads)
        attn.in_proj_weight.copy_(sd[p + "attn.in_proj_weight"])
        attn.in_proj_bias.copy_(sd[p + "attn.in_proj_bias"])
        attn.out_proj.weight.copy_(sd[p + "attn.out_proj.weight"])
        attn.out_proj.bias.copy_(sd[p + "attn.out_proj.bias"])
        y = torch.nn.functional.layer_norm(x, (width,), sd[p + "ln_1.weight"], sd[p + "ln_1.bias"]).permute(1, 0, 2)
        x = x + attn(y, y, y, need_weights=False, attn_mask=mask)[0].permute(1, 0, 2)
        y = torch.nn.functional.layer_norm(x, (width,), sd[p + "ln_2.weight"], sd[p + "ln_2.bias"])
        y = y @ sd[p + "mlp.c_fc.weight"].t() + sd[p + "mlp.c_fc.bias"]
        y = y * torch.sigmoid(1.702 * y)
        x = x + y @ sd[p + "mlp.c_proj.weight"].t() + sd[p + "mlp.c_proj.bias"]
    x = torch.nn.functional.layer_norm(x, (width,), sd["ln_final.weight"], sd["ln_final.bias"])
np.save(out + "/reference.npy", x.numpy().astype(np.float64))
