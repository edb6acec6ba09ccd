"""PPO pieces against hand computations and TorchRL's own modules: the n-step return, the running
normaliser, the fixed exploration std, the one-module collection policy, and the PPO update's
minibatches, eager and compiled."""

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torchrl.data import Bounded
from torchrl.envs import ExplorationType, set_exploration_type

from mol_torchrl.envs import OBSERVATION_DIM
from mol_torchrl.ppo import (
    FixedNormalScale,
    NStepAdvantage,
    PPOUpdate,
    RunningNorm,
    collection_policy,
    make_actor_critic,
    make_advantage,
    make_loss,
)


class ValueInObservation(torch.nn.Module):
    """A critic we control: a state's value is written in its observation's first feature."""

    def forward(self, observation, command):
        return observation[..., :1].clone()


def tiny_batch():
    """[2 envs, 6 steps]. Env 0 terminates at step 1 (its next state, worth 1000, must not count)
    and runs to the end of the batch; env 1 is truncated at step 1 (bootstrapped from its next
    state's value, 70) and terminates at the last step."""
    reward = torch.tensor([[1.0, 2, 3, 4, 5, 6], [6.0, 7, 8, 9, 11, 12]])
    next_value = torch.tensor([[10.0, 1000, 30, 40, 50, 60], [60.0, 70, 80, 90, 110, 120]])
    value = torch.tensor([[100.0, 101, 102, 103, 104, 105], [110.0, 111, 112, 113, 114, 115]])
    terminated = torch.zeros(2, 6, dtype=torch.bool)
    terminated[0, 1] = terminated[1, 5] = True
    truncated = torch.zeros(2, 6, dtype=torch.bool)
    truncated[1, 1] = True
    command = torch.zeros(2, 6, 3)
    return TensorDict(
        observation=value[..., None],
        command=command,
        next=TensorDict(observation=next_value[..., None], command=command, reward=reward[..., None],
                        terminated=terminated[..., None], truncated=truncated[..., None],
                        done=(terminated | truncated)[..., None], batch_size=[2, 6]),
        batch_size=[2, 6],
    )


def test_nstep_value_target_by_hand():
    """G_t = r_t + g r_{t+1} + g^2 r_{t+2} + g^3 V(s'_{t+2}) (n = 3, g = 0.5), cut at a termination
    (no bootstrap), at a truncation (bootstrap from that step's next state) and at the end of the
    batch (bootstrap from the last next state); advantage = G_t - V(s_t)."""
    critic = TensorDictModule(ValueInObservation(), in_keys=["observation", "command"], out_keys=["state_value"])
    batch = NStepAdvantage(critic, gamma=0.5, n=3)(tiny_batch())
    expected = torch.tensor([
        [
            1 + 0.5 * 2,                                # terminated at step 1: no V(s'_1) = 1000
            2.0,                                        # terminates here
            3 + 0.5 * 4 + 0.25 * 5 + 0.125 * 50,        # the full 3-step window, bootstrapped from V(s'_4)
            4 + 0.5 * 5 + 0.25 * 6 + 0.125 * 60,        # the window ends at the batch's last step
            5 + 0.5 * 6 + 0.25 * 60,                    # cut by the end of the batch: V(s'_5)
            6 + 0.5 * 60,
        ],
        [
            6 + 0.5 * 7 + 0.25 * 70,                    # truncated at step 1: bootstrapped from V(s'_1) = 70
            7 + 0.5 * 70,
            8 + 0.5 * 9 + 0.25 * 11 + 0.125 * 110,
            9 + 0.5 * 11 + 0.25 * 12,                   # terminated at the last step: no bootstrap
            11 + 0.5 * 12,
            12.0,
        ],
    ])
    assert expected.tolist() == [[2.0, 2.0, 12.5, 15.5, 23.0, 36.0], [27.0, 42.0, 29.0, 17.5, 17.0, 12.0]]
    torch.testing.assert_close(batch["value_target"], expected[..., None], atol=1e-5, rtol=0)
    value = tiny_batch()["observation"]
    torch.testing.assert_close(batch["state_value"], value, atol=0, rtol=0)
    torch.testing.assert_close(batch["advantage"], expected[..., None] - value, atol=1e-5, rtol=0)


def test_nstep_with_n_1_is_the_one_step_td_target():
    """n = 1: G_t = r_t + g V(s'_t), V(s'_t) dropped where the step terminates."""
    critic = TensorDictModule(ValueInObservation(), in_keys=["observation", "command"], out_keys=["state_value"])
    batch = tiny_batch()
    nxt = batch["next"]
    expected = nxt["reward"] + 0.9 * nxt["observation"] * (~nxt["terminated"])
    out = NStepAdvantage(critic, gamma=0.9, n=1)(batch)
    torch.testing.assert_close(out["value_target"], expected, atol=1e-5, rtol=1e-6)


def test_running_norm_matches_numpy_over_the_concatenated_batches():
    """After updates with batches of different shapes, mean and (biased) variance are numpy's over
    all the rows seen; forward normalises with them and clamps to +-clip."""
    g = torch.Generator().manual_seed(0)
    batches = [torch.randn(4, 3, generator=g) * 2 + 1, torch.randn(2, 5, 3, generator=g) - 3,
               torch.rand(7, 3, generator=g) * 10]
    norm = RunningNorm(3, clip=5.0)
    for x in batches:
        norm.update(x)
    rows = np.concatenate([x.reshape(-1, 3).numpy() for x in batches]).astype(np.float64)
    assert float(norm.count) == 21
    np.testing.assert_allclose(norm.mean.numpy(), rows.mean(0), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(norm.var.numpy(), rows.var(0), rtol=1e-5, atol=1e-6)

    a, b, c = torch.tensor([[0.5], [2.0]]), torch.tensor([[-1.0], [7.0]]), torch.tensor([[4.0], [40.0]])
    expected = (np.concatenate([a.numpy(), b.numpy(), c.numpy()], -1) - rows.mean(0)) / np.sqrt(rows.var(0) + 1e-8)
    assert np.abs(expected).max() > 5  # one feature is clamped
    np.testing.assert_allclose(norm(a, b, c).numpy(), np.clip(expected, -5, 5), rtol=1e-5, atol=1e-5)
    far = norm(torch.full((1, 1), 1e6), torch.full((1, 1), -1e6), torch.zeros(1, 1))
    assert far[0, 0] == 5.0 and far[0, 1] == -5.0  # clamped to +-clip


def test_fixed_normal_scale_is_the_fixed_std():
    """FixedNormalScale passes loc through and gives the fixed std, loc's shape and dtype, any loc."""
    loc = torch.randn(4, 2, 12, generator=torch.Generator().manual_seed(0))
    out_loc, scale = FixedNormalScale(0.3)(loc)
    assert out_loc is loc
    assert scale.shape == loc.shape and scale.dtype == loc.dtype
    assert torch.equal(scale, torch.full((4, 2, 12), 0.3))


@pytest.mark.parametrize("std", ["learned", "fixed"])
def test_collection_policy_is_the_probabilistic_actor(std):
    """collection_policy(actor) draws what the ProbabilisticActor draws: same action, loc, scale and
    log-probability from the same torch seed (RANDOM), the mean under DETERMINISTIC; the
    log-probability is torch's Normal log-density summed over the action."""
    torch.manual_seed(0)
    actor, _, norm = make_actor_critic(Bounded(-1.0, 1.0, shape=(12,)), 45, std=std, init_std=0.4)
    norm.update(torch.randn(100, 48) * 3)  # not the identity normalisation
    policy = collection_policy(actor)
    g = torch.Generator().manual_seed(1)
    td = TensorDict(observation=torch.randn(6, 45, generator=g), command=torch.rand(6, 3, generator=g) * 2 - 1,
                    batch_size=[6])
    keys = ("action", "loc", "scale", "action_log_prob")
    with torch.no_grad():
        with set_exploration_type(ExplorationType.RANDOM):
            torch.manual_seed(7)
            ours = policy(td.clone())
            torch.manual_seed(7)
            theirs = actor(td.clone())
        for key in keys:
            torch.testing.assert_close(ours[key], theirs[key], atol=0, rtol=0, msg=key)  # bit for bit
        assert not torch.allclose(ours["action"], ours["loc"])  # it did draw
        if std == "fixed":
            assert torch.equal(ours["scale"], torch.full((6, 12), 0.4))
        normal = torch.distributions.Normal(ours["loc"], ours["scale"])
        torch.testing.assert_close(ours["action_log_prob"], normal.log_prob(ours["action"]).sum(-1))

        with set_exploration_type(ExplorationType.DETERMINISTIC):
            ours, theirs = policy(td.clone()), actor(td.clone())
        torch.testing.assert_close(ours["action"], ours["loc"], atol=0, rtol=0)
        for key in keys:
            torch.testing.assert_close(ours[key], theirs[key], atol=0, rtol=0, msg=key)  # bit for bit


@pytest.mark.parametrize("std", ["learned", "fixed"])
def test_collection_constants_follow_norm_updates_optimizer_steps_and_loaded_weights(std):
    """The policy's cached per-update constants (sqrt(var + eps), the scale, 2 scale^2, log scale) are
    recomputed after whatever changes what they are made of, and are then what the
    ProbabilisticActor computes, bit for bit, with the same generator state after."""
    torch.manual_seed(0)
    actor, critic, norm = make_actor_critic(Bounded(-1.0, 1.0, shape=(12,)), 45, std=std, init_std=0.4)
    policy = collection_policy(actor)
    g = torch.Generator().manual_seed(1)
    td = TensorDict(observation=torch.randn(6, 45, generator=g), command=torch.rand(6, 3, generator=g) * 2 - 1,
                    batch_size=[6])
    loss = make_loss(actor, critic)
    optim = torch.optim.Adam(loss.parameters(), lr=0.1, fused=True)  # the recipe's optimizer, a large step

    def check():
        with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
            torch.manual_seed(3)
            ours = policy(td.clone())
            after_ours = torch.get_rng_state()
            torch.manual_seed(3)
            theirs = actor(td.clone())
            assert torch.equal(after_ours, torch.get_rng_state())
        for key in ("action", "loc", "scale", "action_log_prob"):
            torch.testing.assert_close(ours[key], theirs[key], atol=0, rtol=0, msg=key)
        return ours

    first = check()
    norm.update(torch.randn(200, 48, generator=g) * 5 + 2)  # in place: the cached std must follow
    second = check()
    assert not torch.equal(first["loc"], second["loc"])
    batch = TensorDict(observation=torch.randn(32, 45, generator=g), command=torch.rand(32, 3, generator=g),
                       action=torch.rand(32, 12, generator=g) * 2 - 1, action_log_prob=-torch.rand(32, generator=g),
                       advantage=torch.randn(32, 1, generator=g), value_target=torch.randn(32, 1, generator=g),
                       state_value=torch.randn(32, 1, generator=g), batch_size=[32])
    terms = loss(batch)
    (terms["loss_objective"] + terms["loss_critic"]).backward()
    optim.step()  # fused Adam writes the parameters in place: the cached scale must follow
    third = check()
    if std == "learned":
        assert not torch.equal(second["scale"], third["scale"])
    fresh, _, _ = make_actor_critic(Bounded(-1.0, 1.0, shape=(12,)), 45, std=std, init_std=0.4)
    actor.load_state_dict(fresh.state_dict())  # a checkpoint restored into the same modules
    fourth = check()
    if std == "learned":
        assert not torch.equal(third["scale"], fourth["scale"])
    # parameters replaced, not written (a multi-process collector's weight sync, assign=True)
    first_layer = policy.net.mlp[0]
    first_layer.weight = torch.nn.Parameter(first_layer.weight.detach() * 2)
    fifth = check()
    assert not torch.equal(fourth["loc"], fifth["loc"])


def random_rollout(n=4, steps=7, seed=1):
    """A collected batch's keys, random: 28 samples by default, so 3 minibatches have two sizes
    (10 and 8)."""
    g = torch.Generator().manual_seed(seed)
    flags = {key: torch.zeros(n, steps, 1, dtype=torch.bool) for key in ("done", "terminated", "truncated")}
    return TensorDict(
        observation=torch.randn(n, steps, OBSERVATION_DIM, generator=g), command=torch.rand(n, steps, 3, generator=g),
        action=torch.rand(n, steps, 12, generator=g) * 2 - 1, action_log_prob=-torch.rand(n, steps, generator=g) * 5,
        next=TensorDict(observation=torch.randn(n, steps, OBSERVATION_DIM, generator=g),
                        command=torch.rand(n, steps, 3, generator=g), reward=torch.randn(n, steps, 1, generator=g),
                        **flags, batch_size=[n, steps]),
        batch_size=[n, steps],
    )


def ppo_update(compile, seed=0):
    torch.manual_seed(seed)
    actor, critic, _ = make_actor_critic(Bounded(-1.0, 1.0, shape=(4, 12)), OBSERVATION_DIM)
    loss = make_loss(actor, critic)
    optim = torch.optim.Adam(loss.parameters(), lr=1e-3)
    return loss, PPOUpdate(loss, make_advantage("gae", critic), optim, epochs=2, minibatches=3, compile=compile)


def test_update_steps_on_the_chunks_of_one_permutation_per_epoch():
    loss, update = ppo_update(compile=False)
    ref_loss, ref = ppo_update(compile=False)
    start = [p.detach().clone() for p in loss.parameters()]
    batch, ref_batch = random_rollout(), random_rollout()
    torch.manual_seed(5)
    update(batch)
    torch.manual_seed(5)  # the loop written out: each chunk of the epoch's permutation indexed
    for _ in range(2):
        with torch.no_grad():
            ref.advantage(ref_batch)
        flat = ref_batch.select(*ref.keys, strict=False).reshape(-1)
        for idx in torch.randperm(flat.shape[0]).chunk(3):
            ref.optim.zero_grad()
            ref.grad_step(flat[idx])
            torch.nn.utils.clip_grad_norm_(ref_loss.parameters(), 1.0)
            ref.optim.step()
    assert not all(torch.equal(a, b) for a, b in zip(loss.parameters(), start))
    for a, b in zip(loss.parameters(), ref_loss.parameters()):
        assert torch.equal(a, b)


def compiled_against_eager(batch, calls):
    """``calls`` updates of a compiled PPOUpdate and an eager one on copies of ``batch``, the
    losses compared each call; (whether each minibatch step skipped Dynamo's guards, the graphs
    compiled by the first call, the graphs compiled at the end, the two loss modules)."""
    from torch._dynamo.eval_frame import _is_skip_guard_eval_unsafe_stance
    from torch._dynamo.utils import counters

    (loss, update), (eager_loss, eager) = ppo_update(compile=True), ppo_update(compile=False)
    compiled_step, skipped = update.grad_step, []

    def recording_step(minibatch):
        skipped.append(_is_skip_guard_eval_unsafe_stance())
        return compiled_step(minibatch)

    update.grad_step = recording_step
    for call in range(calls):
        torch.manual_seed(call)
        losses = update(batch.clone())
        torch.manual_seed(call)
        eager_losses = eager(batch.clone())
        if call == 0:
            graphs = counters["stats"]["unique_graphs"]
        for name in losses:
            assert losses[name] == pytest.approx(eager_losses[name], rel=1e-4, abs=1e-6), (call, name)
    return skipped, graphs, counters["stats"]["unique_graphs"], loss, eager_loss


@pytest.mark.parallel
# Dynamo's first use in a process costs tens of seconds of set-up: the two compiled tests pay it once, in one worker
@pytest.mark.xdist_group("compile")
def test_compiled_update_skipping_guards_after_warm_up_tracks_the_eager_one():
    """With the recipe's compiler (inductor): the first call compiles the minibatch step (24
    samples, 3 minibatches of 8); the second runs that graph with Dynamo's guards skipped and
    compiles nothing more, and the losses and parameters follow the eager update's."""
    skipped, graphs, graphs_after, loss, eager_loss = compiled_against_eager(random_rollout(steps=6), calls=2)
    assert skipped == [False] * 6 + [True] * 6  # 2 epochs x 3 minibatches a call
    assert graphs_after == graphs
    for a, b in zip(loss.parameters(), eager_loss.parameters()):
        torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-5)


@pytest.mark.parallel
@pytest.mark.xdist_group("compile")
def test_two_minibatch_sizes_compile_in_the_first_call_then_run_guard_free(monkeypatch):
    """The recipe's batches split into minibatches of two sizes (10 and 8 here): the first call
    compiles both, the next two skip the guards and compile nothing more. Dynamo's behaviour, so
    checked with its ``aot_eager`` backend (inductor compiles C++ kernels for each graph: the test
    above pays that once)."""
    import functools

    import mol_torchrl.ppo

    monkeypatch.setattr(mol_torchrl.ppo.torch, "compile", functools.partial(torch.compile, backend="aot_eager"))
    skipped, graphs, graphs_after, loss, eager_loss = compiled_against_eager(random_rollout(), calls=3)
    assert skipped == [False] * 6 + [True] * 12
    assert graphs_after == graphs
    for a, b in zip(loss.parameters(), eager_loss.parameters()):
        torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-5)


def test_a_minibatch_no_compiled_graph_fits_turns_the_guards_back_on():
    """Skipping guards makes torch raise where a new graph would be needed; the update then
    steps with the guards on (compiling that graph) and keeps them on."""
    loss, update = ppo_update(compile=False)
    calls, grad_step = [], update.grad_step

    def step_that_needs_a_new_graph(minibatch):
        calls.append(torch._dynamo.eval_frame._is_skip_guard_eval_unsafe_stance())
        if calls[-1]:
            raise RuntimeError("Recompilation triggered with skip_guard_eval_unsafe stance.")
        return grad_step(minibatch)

    update.grad_step, update._skip_guards = step_that_needs_a_new_graph, True  # as compile=True sets it
    batch = random_rollout()
    update(batch.clone())
    assert calls == [False] * 6
    update(batch.clone())  # the first minibatch raises under the stance, then every step is guarded
    assert calls == [False] * 6 + [True] + [False] * 6
    update(batch.clone())
    assert calls == [False] * 6 + [True] + [False] * 12
