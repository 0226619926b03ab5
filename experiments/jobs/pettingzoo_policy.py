"""A horde policy that plays ``horde/waterworld_horde-v0`` through PettingZoo's dicts only.

The one idea: the neoRL agent *is* the multi-agent system the env exposes, so a policy
that reads each agent's observation, reward and info from the dicts and answers in the
actions dict must reproduce the fast loop of :mod:`experiments.jobs.run` exactly — and it
does, step for step, for the same seed. Every learner learns from its own observation
(its cell s, then s'), its own reward (its cumulant c_k) and the body's action; the
arbiter reads its own observation (the game state), superposes the learners'
Q-vectors with horde's compiled kernel (``horde.arbiter.act``) and answers for
``arbiter_0``; each learner answers with the thrust it would itself choose (greedy on
its own Q_k, lowest thrust on ties: it never draws, so the arbiter's random stream is
the fast loop's). The tables stay horde's: one flat float32 buffer of ``Q[s, a, k]``
owned by a :class:`horde.agents.NeoRLAgent`, so that checkpoints, ``value_map`` and
friends work on a policy trained here. The learners learn with horde's per-learner
(GVF) form of the rule, ``horde.learners.learn_learners``, with the cumulant taken from
the reward dict, ``y = c + γ (1 − c) max_a' Q(s', a')``; with the env's place-cell
rewards it is bit for bit ``horde.learners.update_map`` (tested), and with any other
rewards (a wrapper's) it learns what the dicts say. No rule is written here.
"""
from __future__ import annotations

from operator import itemgetter

import numpy as np
from numba import njit

from horde._jit import source_salt
from horde.agents import AgentConfig, NeoRLAgent, initial_priorities, schedule_kwargs
from envs.waterworld.adapter import observe_vector
from horde.arbiter import act as arbiter_act
from horde.arbiter import weigh_eois
from horde.learners import CONSTANT, learn_learners, visit_step_sizes
from horde.maps import KERNEL_MODULES, MI_A
from horde.observation import BODY_SIZE

ARBITER = "arbiter_0"


def _build_kernels(salt, adapter_salt):
    """The policy's kernels; their numba cache keyed to the horde files they inline (salt)
    and to WaterWorld's adapter (adapter_salt)."""

    @njit(cache=True)
    def horde_act(obs, w, body, eois, q, mi, mf, scales, epsilon, box, st, kt, nst, es, ek,
                  qtot, base, num_cells, cell, s_learners, learner_actions, changed):
        """The arbiter's thrust from its observation, and each learner's own greedy thrust.

        obs: float64[4 + 3C] the arbiter's observation, translated by WaterWorld's adapter
        (envs.waterworld.adapter.observe_vector) into body: float64[5] and eois: float64[C, 3]
        scratch, then each EoI weighed by its kind's priority w: float64[2] into (x, y, w)
        (horde.arbiter.weigh_eois); box: the arbiter's Generator
        in a ``horde.rngbox.RngBox`` (cheap to pass per step); mi, mf: the compiled map
        arrays; st, kt, nst, es, ek, qtot: scratch (written: the maps' streams, the EoIs'
        readings and Q_tot, horde.arbiter.act). Learner i answers
        ``argmax_a Q[s_learners[i], a, cell[i]]`` (lowest thrust on ties, no draw) into
        learner_actions: int64[L], whose entries that changed are listed in changed[:n].
        Returns ``(the arbiter's thrust (horde.arbiter.act), n)``. The tables' actions A are
        ``mi[0, MI_A]`` (the four thrusts here).
        """
        salt  # cache key (horde._jit): recompile when an inlined kernel changes
        adapter_salt
        observe_vector(obs, body, eois)
        weigh_eois(eois, w, eois)
        a = arbiter_act(q, mi, mf, body, eois, scales, epsilon, box.rng, st, kt, nst, es, ek, qtot)
        n_a = mi[0, MI_A]
        n = 0
        for i in range(base.shape[0]):
            K = num_cells[i]
            r = base[i] + s_learners[i] * n_a * K + cell[i]
            best = q[r]
            best_a = 0
            for b in range(1, n_a):
                v = q[r + b * K]
                if v > best:
                    best = v
                    best_a = b
            if learner_actions[i] != best_a:
                learner_actions[i] = best_a
                changed[n] = i
                n += 1
        return a, n

    return horde_act


horde_act = _build_kernels(source_salt(*KERNEL_MODULES, "horde.learners", "horde.arbiter"),
                           source_salt("envs.waterworld.adapter"))


def _learner_arrays(agent, rows):
    """(base, num_cells, column): int64[L] each, for learners given as (name, map m, target k):
    where the map's table starts, its columns (the learners it keeps) and the learner's column."""
    base = np.array([agent.qoff[m] for _, m, _ in rows], dtype=np.int64)
    cells = np.array([agent.specs[m].num_learners for _, m, _ in rows], dtype=np.int64)
    column = np.array([agent.specs[m].column(k) for _, m, k in rows], dtype=np.int64)
    return base, cells, column


class HordePolicy:
    """NeoRL's horde as a PettingZoo policy for :class:`envs.horde_env.WaterWorldHordeEnv`.

    env: the env (read once, for its agent names, the learners' maps and cells, the
    board's extent and the creeps' rewards — never its state); config: the agent's
    ``AgentConfig`` (its maps must be the env's); seed: the run seed (the arbiter draws
    from ``horde.agents.agent_generator(seed)``) or rng.

    The learners of a map with one stream (place cells) share one observation in the env
    (the body's state in that map, one array object), so the policy reads it once per
    map; their rewards and infos are read per learner.

    Per step: ``actions = policy.act(observations)``, then after ``env.step``:
    ``policy.learn(observations, rewards, infos)``; after ``env.reset``:
    ``policy.reset(observations, infos)``. The priorities (``config.priorities``) learn
    from the arbiter's reward and info, as ``NeoRLAgent.learn`` does. Learners read their s' from their
    observation, or from their info's ``next_cell`` on the steps whose arbiter info
    reports a board reset or no transition (only then do they differ; a dead board
    teaches nothing). Learners of object-vector maps observe C streams (one per creep)
    and always read their s' from ``next_cell`` (a caught creep is seen where it was
    caught, not where the observation shows it respawned); each stream is one
    transition with cumulant [target(s') == k], learnt stream-major as the fast loop
    does, and their reward (the number of streams that entered the target) is checked
    against those cumulants. ``agent`` is the underlying :class:`NeoRLAgent` (tables, views,
    checkpoints); ``arrow`` the last Q_tot direction (dx, dy) for the env's
    ``render_arrow``.
    """

    def __init__(self, env, config: AgentConfig | str | None = None, seed=None, *, rng=None):
        if config is None:
            config = AgentConfig(name=env.maps, velocity_max=env.velocity_max,
                                 object_vector_keep=env.object_vector_keep)
        elif isinstance(config, str):
            config = AgentConfig(name=config, velocity_max=env.velocity_max,
                                 object_vector_keep=env.object_vector_keep)
        if not isinstance(config, AgentConfig) or config.is_brownian:
            raise ValueError("HordePolicy needs a neoRL AgentConfig (maps), got "
                             f"{getattr(config, 'name', config)!r}")
        if [sp.key for sp in config.maps] != [sp.key for sp in env.specs]:
            raise ValueError(f"the policy's maps {config.name} must be the env's maps {env.maps}")
        if any(sp.v > 1 for sp in config.maps) and config.velocity_max != env.velocity_max:
            raise ValueError(f"the policy's velocity_max={config.velocity_max} must be the env's "
                             f"velocity_max={env.velocity_max}: they define the learners' states")
        if [sp.learners for sp in config.maps] != [sp.learners for sp in env.specs]:
            raise ValueError(f"the policy's object_vector_keep={config.object_vector_keep} must be "
                             f"the env's object_vector_keep={env.object_vector_keep}: they decide "
                             "which learners an object-vector map keeps")
        p = env.params
        if p.noop:
            raise ValueError("the neoRL arbiter uses the four thrusts only: make the env "
                             "with noop=False")
        self.config = config
        self.agent = NeoRLAgent(config.maps, alpha=config.alpha, gamma=config.gamma,
                                terminate=config.terminate, scale=config.scale,
                                epsilon=config.epsilon, extent=p, seed=seed, rng=rng,
                                eoi_weights=initial_priorities(config, p),
                                velocity_max=config.velocity_max, num_eois=p.num_creeps,
                                learn_on=config.learn_on,
                                object_vector_weight=config.object_vector_weight,
                                priorities=config.priorities, priority_rate=config.priority_rate,
                                object_vector_keep=config.object_vector_keep,
                                bad_scale=config.bad_scale, **schedule_kwargs(config))
        a = self.agent
        self.learner_names = [name for name in env.possible_agents if name != ARBITER]
        self.agent_names = [ARBITER] + self.learner_names
        names = [sp.name for sp in a.specs]
        # Learners of the body's one stream (place cells) observe one state and read s' from
        # their observation; learners of maps with a stream per creep (object-vector cells)
        # observe C states and always read s' from their info: two groups.
        one, multi = [], []
        for name in self.learner_names:
            map_name, k = env.learner_target(name)  # the env's public lookup
            m = names.index(map_name)
            mod = a.specs[m].modality
            per_eoi = mod.reads_eois or mod.streams(p.num_creeps) > 1
            (multi if per_eoi else one).append((name, m, k))
        self._one = [name for name, _, _ in one]
        # The env gives every learner of a one-stream map the same observation (the body's
        # state in that map, one shared array): read one learner per map and repeat it.
        maps_one = [m for _, m, _ in one]
        firsts = [i for i in range(len(one)) if i == 0 or maps_one[i] != maps_one[i - 1]]
        self._rep_names = [one[i][0] for i in firsts]
        self._rep_counts = np.diff(np.array(firsts + [len(one)], dtype=np.int64))
        self._rep_get = itemgetter(*self._rep_names) if len(firsts) > 1 else (
            (lambda d, _n=self._rep_names[0]: (d[_n],)) if firsts else (lambda d: ()))
        self._multi = [name for name, _, _ in multi]
        # The visit counts (horde.learners.visit): one update per map and stream that learns.
        self._first_one = np.array(firsts, dtype=np.int64)  # a learner of each one-stream map
        self._maps_one = np.array([one[i][1] for i in firsts], dtype=np.int64)
        self._group_one = np.repeat(np.arange(len(firsts), dtype=np.int64), self._rep_counts)
        maps_multi = [m for _, m, _ in multi]
        self._maps_multi = np.array(sorted(set(maps_multi)), dtype=np.int64)
        self._group_multi = np.searchsorted(self._maps_multi, np.array(maps_multi, dtype=np.int64))
        self._first_multi = np.array([maps_multi.index(m) for m in self._maps_multi.tolist()],
                                     dtype=np.int64)
        self._base, self._num_cells, self._cell = _learner_arrays(a, one)
        # V² of each one-stream learner's map: its target is its state // V² (horde.modalities.velocity)
        self._v2 = np.array([a.specs[m].v ** 2 for _, m, _ in one], dtype=np.int64)
        self._cell_change = config.learn_on == "cell_change"
        self._streams = p.num_creeps
        self._m_base, self._m_num_cells, self._m_cell = _learner_arrays(a, multi)
        self._m_target = np.array([k for _, _, k in multi], dtype=np.int64)  # what pays each
        # the target a stream's state is in: its base state (s // V², horde.modalities.velocity)
        self._m_vv = np.array([a.specs[m].v ** 2 for _, m, _ in multi], dtype=np.int64)
        # act(): each learner answers for one state (a multi-stream learner for its first)
        self._act_base = np.concatenate([self._base, self._m_base])
        self._act_cells = np.concatenate([self._num_cells, self._m_num_cells])
        self._act_cell = np.concatenate([self._cell, self._m_cell])
        self._act_names = self._one + self._multi
        num = len(self._act_names)
        self._get = itemgetter(*self._one) if len(self._one) > 1 else (
            (lambda d, _n=self._one[0]: (d[_n],)) if self._one else (lambda d: ()))
        self._get_multi = itemgetter(*self._multi) if len(self._multi) > 1 else (
            (lambda d, _n=self._multi[0]: (d[_n],)) if self._multi else (lambda d: ()))
        self._next_cell = itemgetter("next_cell")
        self._transition = itemgetter("transition")
        self._eois = np.zeros((p.num_creeps, 3), dtype=np.float64)
        self._body = np.zeros(BODY_SIZE, dtype=np.float64)
        # The learners' answers change a few at a time: a kept dict, updated where they did.
        self._learner_actions = np.full(num, -1, dtype=np.int64)
        self._changed = np.zeros(num, dtype=np.int64)
        self._actions = dict.fromkeys(self.agent_names, 0)
        self._qtot = np.zeros(self.agent.num_actions, dtype=np.float64)
        self._s = None  # each one-stream learner's current observation (its state)
        self._ms = None  # each multi-stream learner's observation: int64[L_multi, C]
        self._no_ms = np.zeros((0, self._streams), dtype=np.int64)
        self._s_act = None  # the state each learner answers for in act()
        self._a = None  # the thrust the arbiter sent

    # -- reading the dicts -------------------------------------------------------
    def _cells(self, observations) -> np.ndarray:
        """int64[L_one]: each one-stream learner's own observation (its map's state of the body).

        One read per map: the env's learners of a one-stream map share their observation.
        """
        reps = np.fromiter(self._rep_get(observations), np.int64, len(self._rep_names))
        return np.repeat(reps, self._rep_counts)

    def _stream_states(self, values) -> np.ndarray:
        """int64[L_multi, C]: the multi-stream learners' own observations (or s')."""
        if not self._multi:
            return np.zeros((0, self._streams), dtype=np.int64)
        return np.array(values, dtype=np.int64).reshape(len(self._multi), self._streams)

    def _observe(self, observations, s=None) -> None:
        """Each learner's current observation; ``s``: the one-stream learners', if read already."""
        self._s = self._cells(observations) if s is None else s
        if self._multi:
            self._ms = self._stream_states(self._get_multi(observations))
            self._s_act = np.concatenate([self._s, self._ms[:, 0]])
        else:
            self._ms = self._no_ms
            self._s_act = self._s

    def reset(self, observations, infos=None) -> None:
        """Start an episode from the reset observations (the tables are kept)."""
        self._observe(observations)
        self._a = None
        if infos is not None and ARBITER in infos:
            self.agent.begin(infos[ARBITER])  # an oracle reads what the game pays

    def act(self, observations) -> dict:
        """The actions dict: the arbiter's thrust for ``arbiter_0``, every learner's own."""
        if self._s is None:
            self.reset(observations)
        a = self.agent
        action, n = horde_act(observations[ARBITER], a.w, self._body, self._eois,
                              a.q, a.mi, a.mf, a.scales, a.config.epsilon, a.rng_box,
                              a._st, a._kt,
                              a._nst, a._es, a._ek, self._qtot, self._act_base,
                              self._act_cells, self._act_cell, self._s_act,
                              self._learner_actions, self._changed)
        actions = self._actions
        if n:
            names = self._act_names
            la = self._learner_actions
            actions.update([(names[i], int(la[i])) for i in self._changed[:n].tolist()]
                           if n < 64 else zip(names, la.tolist()))
        self._a = action = int(action)
        out = actions.copy()
        out[ARBITER] = action
        return out

    def learn(self, observations, rewards, infos) -> bool:
        """Every learner learns from its own s, reward and s'; returns whether it learnt.

        Needs the step's actions to have come from :meth:`act` (the body's thrust).
        """
        if self._a is None:
            raise RuntimeError("learn() before act(): the body's thrust is unknown")
        s_tm1, ms_tm1 = self._s, self._ms
        body = infos[ARBITER]
        # The priorities first, on every step (the agent's kernel: LMS or the oracle's info).
        self.agent._learn_priorities(body, rewards[ARBITER])
        learnt = False
        a = self.agent
        s_next = None
        if self._one:
            learnt = True
            s_next = self._cells(observations)
            if body["board_reset"] or not body["transition"]:
                # Only on these steps does a learner's s' (its info) differ from its observation.
                learner_infos = self._get(infos)
                transitions = np.fromiter(map(self._transition, learner_infos), np.bool_,
                                          len(learner_infos))
                s_t = np.fromiter(map(self._next_cell, learner_infos), np.int64,
                                  len(learner_infos))
                learnt = bool(transitions.any())
            else:
                transitions = None
                s_t = s_next
            if learnt and self._cell_change:
                # learn_on="cell_change": a learner learns only when its map's cell changed
                # (the target part of its state, so a velocity change alone does not count)
                moved = (s_tm1 // self._v2) != (s_t // self._v2)
                transitions = moved if transitions is None else transitions & moved
            if learnt:
                c_t = np.fromiter(self._get(rewards), np.float32, len(self._one))
                # each map that learns counts one visit of its (s, a); learners read its α
                units = (np.ones(self._maps_one.size, dtype=np.bool_) if transitions is None
                         else np.logical_or.reduceat(transitions, self._first_one))
                alpha = self._step_sizes(self._maps_one[units], s_tm1[self._first_one[units]],
                                         units, self._group_one)
                if transitions is None or transitions.all():
                    learn_learners(a.q, self._base, self._num_cells, self._cell, s_tm1,
                                   self._a, s_t, c_t, alpha, a.gamma32, a.config.terminate,
                                   a.arrays.flush_subnormals, a.num_actions)
                else:
                    keep = np.flatnonzero(transitions)
                    learn_learners(a.q, self._base[keep], self._num_cells[keep],
                                   self._cell[keep], s_tm1[keep], self._a, s_t[keep], c_t[keep],
                                   alpha if np.ndim(alpha) == 0 else alpha[keep], a.gamma32,
                                   a.config.terminate, a.arrays.flush_subnormals, a.num_actions)
        if self._multi:
            learnt = self._learn_streams(ms_tm1, rewards, infos) or learnt
        if learnt:
            a.steps += 1
        self._observe(observations, s_next)
        self._a = None
        return learnt

    def _learn_streams(self, ms_tm1, rewards, infos) -> bool:
        """The multi-stream learners: stream j of learner i is one transition (s_ij, a, s_ij')
        with cumulant [target(s_ij') == k_i]; learner i's streams in creep order, as the
        fast loop's stream-major order gives them (learner i touches its column only).
        s' is the learner's info ``next_cell`` (a caught creep where it was caught), its
        reward the number of its streams that entered its target (checked)."""
        learner_infos = self._get_multi(infos)
        transitions = np.fromiter(map(self._transition, learner_infos), np.bool_,
                                  len(learner_infos))
        if not transitions.any():
            return False
        ms_t = self._stream_states(list(map(self._next_cell, learner_infos)))
        hit = (ms_t // self._m_vv[:, None]) == self._m_target[:, None]  # [L, C] cumulants
        paid = np.fromiter(self._get_multi(rewards), np.float64, len(self._multi))
        if not np.array_equal(hit.sum(axis=1), paid):
            raise ValueError("a multi-stream learner's reward is not the number of its streams "
                             "that entered its target: the rewards are not the env's")
        keep = np.flatnonzero(transitions)
        c = self._streams
        # stream-major: (j, i) for j in streams for i in learners
        idx = np.tile(keep, c)
        j = np.repeat(np.arange(c), keep.size)
        if self._cell_change:  # a stream learns only when its target cell changed
            vv = self._m_vv[idx]
            sel = (ms_tm1[idx, j] // vv) != (ms_t[idx, j] // vv)
            idx, j = idx[sel], j[sel]
        a = self.agent
        # the visits: map by map, each map's streams in order (the fast loop's order); a
        # (map, stream) learns when any of its learners does (they all see the same stream)
        g = self._group_multi[idx]
        on = np.zeros((self._maps_multi.size, c), dtype=np.bool_)
        on[g, j] = True
        um, uj = np.nonzero(on)  # row-major: map by map, streams in order
        unit = np.full(on.shape, -1, dtype=np.int64)
        unit[um, uj] = np.arange(um.size)
        alpha = self._step_sizes(self._maps_multi[um], ms_tm1[self._first_multi[um], uj],
                                 None, unit[g, j])
        learn_learners(a.q, self._m_base[idx], self._m_num_cells[idx], self._m_cell[idx],
                       np.ascontiguousarray(ms_tm1[idx, j]), self._a,
                       np.ascontiguousarray(ms_t[idx, j]), hit[idx, j].astype(np.float32),
                       alpha, a.gamma32, a.config.terminate,
                       a.arrays.flush_subnormals, a.num_actions)
        return True

    def _step_sizes(self, maps, states, units, learner_unit):
        """The learners' step size: ``alpha32`` for the constant schedule (nothing counted),
        else count one visit per learning (map, stream) unit (maps, states: int64[U], in the
        fast loop's order) and return float32[L], learner i's unit's α (its unit ``learner_unit[i]``, an index
        into the units, or, with a mask ``units`` over all units, into them before masking)."""
        a = self.agent
        if a.schedule_code == CONSTANT:  # one α for all, and nothing counted (learn_streams)
            return a.alpha32
        out = np.zeros(maps.size, dtype=np.float32)
        visit_step_sizes(a.counts, np.ascontiguousarray(maps), np.ascontiguousarray(states),
                         self._a, a.schedule_code, a.alpha32, a.schedule_params, out,
                         a.num_actions)
        if units is not None:
            full = np.zeros(units.size, dtype=np.float32)
            full[units] = out
            out = full
        return out[learner_unit]

    @property
    def qtot(self) -> np.ndarray:
        """Q_tot(s, ·) of the last act: float64[4] (0 up, 1 left, 2 right, 3 down)."""
        return self._qtot.copy()

    @property
    def arrow(self) -> tuple[float, float]:
        """The direction Q_tot points to, (dx, dy) = (Q_right − Q_left, Q_down − Q_up)."""
        q = self._qtot
        return float(q[2] - q[1]), float(q[3] - q[0])


class OraclePolicy:
    """The oracle (envs.waterworld.oracle) as a PettingZoo policy: it drives ``arbiter_0`` alone.

    env: the horde env (read once, for its game parameters); params: the oracle's
    ``experiments.baseline_config.OracleParams`` (default: its defaults). The oracle reads
    the arbiter's observation (the game's) and, in :meth:`learn`, the arbiter's info
    (``kind_rewards``: what pays next); it learns nothing, and the learners answer
    nothing (the env records no action for them). Same interface as :class:`HordePolicy`:
    ``reset``, ``act``, ``learn``; ``agent`` is the :class:`envs.waterworld.oracle.OracleAgent`.
    """

    def __init__(self, env, params=None):
        from experiments.jobs.oracle_run import make_oracle

        self.agent = make_oracle(env.params, params)

    def reset(self, observations, infos=None) -> None:
        """A new game: the oracle forgets the previous observation, reads what pays."""
        self.agent.begin(None if infos is None else infos.get(ARBITER))

    def act(self, observations) -> dict:
        """``{arbiter_0: thrust}``: the oracle's thrust from the arbiter's observation."""
        return {ARBITER: self.agent.act(observations[ARBITER])}

    def learn(self, observations, rewards, infos) -> bool:
        """Nothing to learn: reads the arbiter's info (``kind_rewards``); returns False."""
        return self.agent.learn(None, None, None, infos[ARBITER])


def play(env, policy: HordePolicy | OraclePolicy, steps: int, seed=None) -> np.ndarray:
    """Reset ``env`` with ``seed`` and let ``policy`` play ``steps`` steps; float64[steps] rewards.

    Stops early if every agent finishes (episodic ending or max_cycles).
    """
    observations, infos = env.reset(seed=seed)
    policy.reset(observations, infos)
    trace = np.zeros(steps, dtype=np.float64)
    for t in range(steps):
        actions = policy.act(observations)
        observations, rewards, terminations, truncations, infos = env.step(actions)
        policy.learn(observations, rewards, infos)
        trace[t] = rewards[ARBITER]
        if not env.agents:
            return trace[:t + 1]
    return trace
