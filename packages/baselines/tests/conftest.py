import torch

torch.set_num_threads(1)  # as EPyMARL measures, and so that runs repeat exactly
