"""Subnormals flushed to zero in the updates of agents whose maps ask (object-vector cells)."""
import numpy as np
from numba import njit

from envs.waterworld import GameParams
from experiments.jobs.run import run
from horde.agents import AgentConfig
from horde.fpmode import FTZ_DAZ, SUPPORTED, flush_begin_if, flush_end, read_mode
from horde.learners import learn_learners, learn_streams
from horde.maps import MI_FLUSH, Board, MapArrays
from horde.modality import with_keep

TINY = np.finfo(np.float32).tiny


@njit
def _product_in_and_out(xy, out):
    """Modes (before, inside, after) around a flush region; out = (x*y inside, x*y after).

    The operands are read from memory on each side (the mode switches are opaque to the
    compiler, so it cannot reuse a product computed on the other side).
    """
    before = read_mode()
    old = flush_begin_if(True)
    inside = read_mode()
    out[0] = xy[0] * xy[1]
    flush_end(old)
    out[1] = xy[0] * xy[1]
    return before, inside, read_mode()


def _subnormals(q):
    return int(np.count_nonzero((np.abs(q) < TINY) & (q != 0)))


def test_the_region_flushes_subnormals_and_restores_the_mode():
    out = np.zeros(2, dtype=np.float32)
    before, inside, after = _product_in_and_out(np.full(2, 1e-20, dtype=np.float32), out)
    p_in, p_out = out
    assert 0 < p_out < TINY  # IEEE outside: 1e-40 is a subnormal float32
    control = ~0x3F  # MXCSR bits 0-5 are sticky exception flags (the product outside sets one)
    assert after & control == before & control
    if SUPPORTED:  # x86-64: this machine
        assert before & FTZ_DAZ == 0, "the process runs without the modes by default"
        assert inside & control == (before | FTZ_DAZ) & control and p_in == 0.0
    else:  # elsewhere the region is a no-op
        assert p_in == p_out


def test_object_vector_maps_ask_place_maps_do_not():
    board = Board()
    assert not MapArrays("N3+N7v3+N23", board).flush_subnormals
    arrays = MapArrays("N7+O11", board)
    assert arrays.flush_subnormals
    assert arrays.mi[:, MI_FLUSH].tolist() == [0, 1]


def _tiny_tables(arrays):
    """Tables whose every value is just above the smallest normal float32."""
    return np.full(arrays.total_floats, np.float32(1.5) * TINY, dtype=np.float32)


def test_learn_streams_flushes_for_an_agent_with_an_object_vector_map():
    # gamma * 1.5 tiny = 0.75 tiny is subnormal: written as is for a place-only agent,
    # flushed to 0 for one with an O map (its place map included: the mode is per agent).
    gamma, alpha = np.float32(0.5), np.float32(1.0)
    for maps, flushed in (("N3", False), ("N3+O3", True)):
        arrays = MapArrays(with_keep(maps, 1), Board(), num_eois=1)  # O3: all 9 learners
        q = _tiny_tables(arrays)
        st_tm1, kt_tm1, nst = arrays.stream_buffers()
        st_t, kt_t, _ = arrays.stream_buffers()
        nst[:] = 1
        st_t[:, 0] = kt_t[:, 0] = 1  # every map's stream enters target 1 from state 0
        y = np.zeros(arrays.max_targets, dtype=np.float32)
        learn_streams(q, arrays.mi, st_tm1, kt_tm1, 0, st_t, kt_t, nst, alpha, gamma, True, y)
        row = q[:9]  # N3: Q[0, 0, :], the row just written (target 1 was entered: value 1)
        assert row[1] == 1.0
        others = np.delete(row, 1)
        if flushed:
            assert np.all(others == 0.0) and _subnormals(q) == 0
        else:
            assert np.all((others > 0) & (others < TINY))


def test_learn_learners_flushes_on_request_as_learn_streams_does():
    arrays = MapArrays(with_keep("O3", 1), Board(), num_eois=1)  # all 9 learners
    gamma, alpha = np.float32(0.5), np.float32(1.0)
    k = np.arange(9, dtype=np.int64)
    args = (np.zeros(9, dtype=np.int64), np.full(9, 9, dtype=np.int64), k,
            np.zeros(9, dtype=np.int64), 0, np.full(9, 1, dtype=np.int64),
            (k == 1).astype(np.float32), alpha, gamma, True)
    q_on, q_off = _tiny_tables(arrays), _tiny_tables(arrays)
    learn_learners(q_on, *args, True)
    learn_learners(q_off, *args)
    q_ref = _tiny_tables(arrays)
    st_tm1, kt_tm1, nst = arrays.stream_buffers()
    st_t, kt_t, _ = arrays.stream_buffers()
    nst[:] = 1
    st_t[0, 0] = kt_t[0, 0] = 1
    learn_streams(q_ref, arrays.mi, st_tm1, kt_tm1, 0, st_t, kt_t, nst, alpha, gamma, True,
                  np.zeros(9, dtype=np.float32))
    assert np.array_equal(q_on.view(np.uint32), q_ref.view(np.uint32))
    assert _subnormals(q_on) == 0 and _subnormals(q_off) == 8


def test_a_run_of_an_object_vector_agent_stores_no_subnormal_a_place_agent_keeps_ieee():
    # Seed 0, 150,000 steps: N23+O11 pins the body to a wall and, without the modes, its
    # N23 table fills with subnormals (18,020); N3+N7+N23 keeps its 24 (IEEE, as always).
    ov = run(GameParams(), AgentConfig("N23+O11"), 150_000, 0, keep_agent=True).agent
    place = run(GameParams(), AgentConfig("N3+N7+N23"), 150_000, 0, keep_agent=True).agent
    assert _subnormals(ov.q) == 0
    assert _subnormals(place.q) > 0
