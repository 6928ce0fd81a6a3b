"""MPOConfig: paper defaults, strict loading, validation."""

import pytest

from myomorph.rl.config import MPOConfig, pendulum_config


def test_defaults_follow_paper_table4_and_tonic():
    cfg = MPOConfig()
    assert cfg.actor_sizes == (256, 256) and cfg.critic_sizes == (256, 256)
    assert cfg.activation == "relu" and (cfg.std_min, cfg.std_max) == (1e-4, 1.0)
    assert cfg.observation_normalizer and not cfg.return_normalizer
    assert cfg.target_coeff == 0.005
    assert cfg.num_samples == 20 and cfg.critic_num_samples == 20
    assert (cfg.epsilon, cfg.epsilon_mean, cfg.epsilon_std) == (0.1, 1e-3, 1e-6)
    assert cfg.per_dim_constraining and cfg.action_penalization
    assert cfg.buffer_size == 1_000_000 and cfg.steps_before_batches == 50_000
    assert cfg.steps_between_batches == 50 and cfg.batch_iterations == 50
    assert cfg.batch_size == 100 and cfg.n_step == 3 and cfg.discount == 0.99
    assert (cfg.lr_actor, cfg.lr_critic, cfg.lr_dual) == (3e-4, 1e-3, 1e-2)
    assert (cfg.clip_actor, cfg.clip_critic) == (0.0, 0.0)
    assert (cfg.parallel, cfg.sequential, cfg.num_envs) == (20, 10, 200)


def test_from_dict_rejects_unknown_key_by_name():
    with pytest.raises(KeyError, match="lr_actr"):
        MPOConfig.from_dict({"lr_actr": 1e-3})


def test_from_dict_coerces_and_checks_types():
    cfg = MPOConfig.from_dict({"steps_before_batches": 5e4, "lr_actor": 1, "actor_sizes": [64]})
    assert cfg.steps_before_batches == 50_000 and isinstance(cfg.steps_before_batches, int)
    assert cfg.lr_actor == 1.0 and cfg.actor_sizes == (64,)
    with pytest.raises(TypeError, match="batch_size"):
        MPOConfig.from_dict({"batch_size": "100"})
    with pytest.raises(TypeError, match="return_normalizer"):
        MPOConfig.from_dict({"return_normalizer": 1})
    with pytest.raises(TypeError, match="batch_size"):
        MPOConfig.from_dict({"batch_size": 10.5})


@pytest.mark.parametrize(
    "changes",
    [
        {"discount": 1.0},
        {"batch_size": 0},
        {"std_min": 2.0},
        {"activation": "gelu"},
        {"env_state": "magic"},
        {"target_coeff": 0.0},
        {"lr_dual": -1.0},
        {"actor_sizes": []},
    ],
)
def test_validation_rejects_bad_values(changes):
    with pytest.raises(ValueError):
        MPOConfig.from_dict(changes)


def test_toml_roundtrip_and_unknown_key(tmp_path):
    path = tmp_path / "mpo.toml"
    path.write_text("[mpo]\nlr_actor = 1e-3\nbatch_size = 256\nreturn_normalizer = true\n")
    cfg = MPOConfig.from_toml(path, table="mpo")
    assert (cfg.lr_actor, cfg.batch_size, cfg.return_normalizer) == (1e-3, 256, True)
    path.write_text("lr_actor = 1e-3\nbogus_key = 3\n")
    with pytest.raises(KeyError, match="bogus_key"):
        MPOConfig.from_toml(path)


def test_to_dict_roundtrip_and_replace():
    cfg = pendulum_config(lr_actor=1e-3)
    assert MPOConfig.from_dict(cfg.to_dict()) == cfg
    assert cfg.replace(batch_size=64).batch_size == 64
    assert cfg.num_envs == 1
