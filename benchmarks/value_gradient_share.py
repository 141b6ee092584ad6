"""How much of a PPO update's gradient on the *actor's* parameters comes from the value loss (#31, the late
collapse). With ``critic: local`` the value function reads the actor's features extractor, so the value loss
moves the actor, and PPO's clip (which bounds only the policy loss's ratios) does not bound that move.

For each model zip: fly one rollout of the model on its own scenario and settings (SB3's buffer, GAE as in
training), then take PPO's loss terms on the whole batch at the rollout's policy (every ratio 1) and report the
gradient norms on the actor's parameters (its extractor, its MLP, the action head): of the policy loss, of
``vf_coef`` x the value loss, and the share of the value term in their sum, plus the mean action change of one
step of each alone at the run's learning rate where the zip was saved (plain SGD, not Adam; SB3's clipping of the
gradient norm over all parameters at ``max_grad_norm`` applied, which a large value gradient tightens for the actor
even when the extractors are separate). The zip's ``vf_coef``, ``max_grad_norm``, ``gamma`` and ``gae_lambda``.
Models on today's observation layout.

    .venv/bin/python benchmarks/value_gradient_share.py models/authors-code/consecutive.zip [MORE.zip ...]
        [--n-envs 8] [--n-agents 3] [--n-steps 256] [--seed 0]
"""
from __future__ import annotations

import argparse
import sys

import torch as th
from stable_baselines3 import PPO

from corridorsb3.envs.vec import make_vec_env
from corridorsb3.learn.imitation import actor_mean
from corridorsb3.learn.card import ModelCard
from corridorsb3.learn.modelio import load_policy, model_env, policy_class, policy_kwargs, read_card
from corridorsb3.learn.train_config import schedule


def actor_parameters(policy) -> list[th.nn.Parameter]:
    """What the actor's mean action depends on."""
    return (list(policy.pi_features_extractor.parameters()) + list(policy.mlp_extractor.policy_net.parameters())
            + list(policy.action_net.parameters()))


def _grads(loss: th.Tensor, params: list[th.nn.Parameter]) -> list[th.Tensor]:
    return [g if g is not None else th.zeros_like(p)
            for g, p in zip(th.autograd.grad(loss, params, retain_graph=True, allow_unused=True), params)]


def _norm(grads: list[th.Tensor]) -> float:
    return float(th.sqrt(sum((g ** 2).sum() for g in grads)))


def _learning_rate(card: ModelCard) -> float:
    """The run's learning rate where the zip was saved (its schedule at the progress remaining then)."""
    lr = schedule(card.hyperparams.learning_rate)
    left = 1.0 - float(card.timesteps) / float(card.total_timesteps or 1)
    return float(lr(max(left, 0.0))) if callable(lr) else float(lr)


def measure(path: str, n_envs: int, n_agents: int, n_steps: int, seed: int) -> dict[str, float]:
    trained, card = load_policy(path)
    hp = card.hyperparams
    lr, vf_coef, max_grad_norm = _learning_rate(card), float(hp.vf_coef), float(hp.max_grad_norm)
    venv = make_vec_env(card.scenario, n_agents=n_agents, n_envs=n_envs, seed=seed,
                        critic_slots=card.slots, **model_env(card).kwargs())
    model = PPO(policy_class(card), venv, policy_kwargs=policy_kwargs(card), n_steps=n_steps, seed=seed,
                gamma=float(hp.gamma), gae_lambda=float(hp.gae_lambda), device="cpu", verbose=0)
    model.policy.load_state_dict(trained.state_dict())
    _, callback = model._setup_learn(n_steps * venv.num_envs, callback=None)  # SB3's empty callback, initialised
    model.collect_rollouts(venv, callback, model.rollout_buffer, n_rollout_steps=n_steps)
    data = next(model.rollout_buffer.get(batch_size=None))
    policy = model.policy
    policy.set_training_mode(False)
    values, log_prob, _ = policy.evaluate_actions(data.observations, data.actions)
    adv = (data.advantages - data.advantages.mean()) / (data.advantages.std() + 1e-8)
    ratio = th.exp(log_prob - data.old_log_prob)
    policy_loss = -(adv * ratio).mean()
    value_loss = vf_coef * ((data.returns - values.flatten()) ** 2).mean()
    params = actor_parameters(policy)
    g_pi, g_v = _grads(policy_loss, params), _grads(value_loss, params)
    all_params = [p for p in policy.parameters() if p.requires_grad]
    total = _norm(_grads(policy_loss + value_loss, all_params))
    clip = min(1.0, max_grad_norm / (total + 1e-6))
    obs = data.observations
    with th.no_grad():
        base = actor_mean(policy, obs).clone()
    moves, saved = {}, [p.detach().clone() for p in params]
    for name, grads in (("policy", g_pi), ("value", g_v)):
        with th.no_grad():
            for p, g in zip(params, grads):
                p.sub_(lr * clip * g)
            moves[name] = float((actor_mean(policy, obs) - base).abs().mean())
            for p, keep in zip(params, saved):
                p.copy_(keep)
    return {"value_loss": value_loss.item() / vf_coef, "policy_grad": _norm(g_pi), "value_grad": _norm(g_v),
            "value_share": _norm(g_v) / (_norm(g_pi) + _norm(g_v) + 1e-12), "clip_scale": clip, "lr": lr,
            "move_policy": moves["policy"], "move_value": moves["value"]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("models", nargs="+")
    ap.add_argument("--n-envs", type=int, default=8)
    ap.add_argument("--n-agents", type=int, default=3)
    ap.add_argument("--n-steps", type=int, default=256)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    th.set_num_threads(1)
    print("model | critic | value loss | actor |g|: policy, value | value share | clip scale | mean action move: "
          "policy, value (one SGD step at the run's learning rate, clipped)")
    for path in args.models:
        critic = read_card(path).policy_kwargs.critic
        r = measure(path, args.n_envs, args.n_agents, args.n_steps, args.seed)
        print(f"{path} | {critic} | {r['value_loss']:.2f} | {r['policy_grad']:.3g}, {r['value_grad']:.3g} | "
              f"{100 * r['value_share']:.0f} % | {r['clip_scale']:.3f} | {r['move_policy']:.2e}, "
              f"{r['move_value']:.2e} (lr {r['lr']:.2e})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
