import torch

from forceloco.nets.normalizer import EPS, EmpiricalNormalizer


def test_running_stats_match_the_pooled_batches():
    torch.manual_seed(0)
    norm = EmpiricalNormalizer(3)
    batches = [torch.randn(50, 3) * 4 + 2, torch.randn(7, 3), torch.randn(100, 3) * 0.5 - 1]
    for b in batches:
        norm.update(b)
    data = torch.cat(batches)
    assert torch.allclose(norm.mean, data.mean(0), atol=1e-5)
    assert torch.allclose(norm.std, data.std(0, unbiased=False), atol=1e-5)
    x = torch.randn(4, 3)
    assert torch.allclose(norm(x), (x - norm.mean) / (norm.std + EPS))
    assert torch.allclose(norm.inverse(norm(x)), x, atol=1e-6)


def test_freezes_after_its_sample_budget():
    norm = EmpiricalNormalizer(2, until=100)
    norm.update(torch.ones(100, 2))
    assert norm.frozen
    norm.update(torch.full((10, 2), 50.0))
    assert torch.allclose(norm.mean, torch.ones(2)) and float(norm.count) == 100
