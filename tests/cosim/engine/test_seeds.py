"""Random streams: keyed by vehicle id (not slot), independent per purpose and role, stable."""

from __future__ import annotations

import numpy as np

from cosim.engine.seeds import Purpose, Role, Streams, id_words


def draws(streams: Streams, purpose: Purpose, *index: int | str) -> np.ndarray:
    return streams.generator(purpose, *index).integers(0, 2**32, 8)


def test_id_words_are_pinned() -> None:
    # Pinned: a change here silently changes every draw of every shipped result.
    assert id_words("leader") == (157702989, 173826627)
    assert id_words("follower") == (3839708167, 4033096211)
    first = Streams(1).generator(Purpose.SENSOR, "leader").integers(0, 2**32, 3)
    assert first.tolist() == [2006994132, 2633067162, 820690078]


def test_a_vehicles_stream_does_not_depend_on_its_slot_or_on_others() -> None:
    streams = Streams(7)
    alone = streams.generators(Purpose.MAC_BACKOFF, ("car_9",))[0].integers(0, 2**32, 8)
    among = streams.generators(Purpose.MAC_BACKOFF, ("a", "b", "car_9", "c"))[2]
    np.testing.assert_array_equal(alone, among.integers(0, 2**32, 8))


def test_ids_purposes_roles_and_seeds_give_distinct_streams() -> None:
    base = draws(Streams(3), Purpose.SENSOR, "leader")
    others = [
        draws(Streams(3), Purpose.SENSOR, "follower"),
        draws(Streams(3), Purpose.MAC_BACKOFF, "leader"),
        draws(Streams(3, Role.TRAINING), Purpose.SENSOR, "leader"),
        draws(Streams(4), Purpose.SENSOR, "leader"),
    ]
    for other in others:
        assert not np.array_equal(base, other)


def test_same_inputs_same_streams() -> None:
    np.testing.assert_array_equal(
        draws(Streams(5), Purpose.FILTER, "leader"), draws(Streams(5), Purpose.FILTER, "leader")
    )


def test_counter_key_drives_a_philox_stream_reproducibly() -> None:
    key = Streams(2).counter_key(Purpose.CHANNEL_STATE)
    assert key.shape == (2,) and key.dtype == np.uint64
    np.testing.assert_array_equal(key, Streams(2).counter_key(Purpose.CHANNEL_STATE))
    assert not np.array_equal(key, Streams(3).counter_key(Purpose.CHANNEL_STATE))
    # the same (key, counter) gives the same draws whichever link asked first
    a = np.random.Generator(np.random.Philox(key=key, counter=[5, 0, 0, 0])).random(4)
    np.random.Generator(np.random.Philox(key=key, counter=[9, 0, 0, 0])).random(4)
    b = np.random.Generator(np.random.Philox(key=key, counter=[5, 0, 0, 0])).random(4)
    np.testing.assert_array_equal(a, b)
