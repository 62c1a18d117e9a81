"""Which clusters are objects on the table: a stack is, a shelf floating over the table and a post
taller than any household object are not (each listed with why)."""

import numpy as np

from hgc.perception.objects import leave_out_non_objects


def _box(rng, lo, hi, n=300):
    return rng.uniform(lo, hi, (n, 3))


def _with_table(rng, cloud, labels, half=0.4, n=6000):
    """The cloud and labels with a table top (|x|, |y| <= half, z = 0, label -1) around them."""
    table = np.c_[rng.uniform(-half, half, (n, 2)), np.zeros(n)]
    return np.vstack([cloud, table]), np.r_[labels, np.full(n, -1)]


def test_an_object_resting_on_another_is_kept_and_a_floating_shelf_is_not():
    rng = np.random.default_rng(0)
    cup = _box(rng, [-0.05, -0.05, 0.0], [0.03, 0.03, 0.10])  # 10 cm tall, on the table
    lid = _box(rng, [-0.04, -0.04, 0.105], [0.02, 0.02, 0.13])  # on the cup (5 mm stereo gap)
    on_lid = _box(rng, [-0.03, -0.03, 0.135], [0.01, 0.01, 0.16])  # a stack of three
    shelf = _box(rng, [0.2, -0.1, 0.15], [0.3, 0.0, 0.2])  # floating 15 cm over the table, touching nothing
    post = _box(rng, [0.1, 0.1, 0.0], [0.12, 0.12, 0.6])  # a 60 cm post: a robot's base
    cloud, labels = _with_table(rng, np.vstack([cup, lid, on_lid, shelf, post]), np.repeat([0, 1, 2, 3, 4], 300))
    kept, out = leave_out_non_objects(cloud, labels, 0.35)
    assert (kept[:900] == labels[:900]).all() and (kept[900:1500] == -1).all()
    why = {row["cluster"]: row["why"] for row in out}
    assert set(why) == {3, 4} and "not on the table or an object" in why[3] and "taller" in why[4]
    assert out[0]["mask"][900:1200].all() and out[0]["base_m"] > 0.14


def test_a_cluster_longer_than_any_object_is_left_out():
    rng = np.random.default_rng(1)
    plate = _box(rng, [0.0, -0.3, 0.0], [0.3, 0.3, 0.02], 1200)  # 60 cm of a robot's mount plate
    cup = _box(rng, [-0.2, -0.05, 0.0], [-0.12, 0.03, 0.10])
    cloud, labels = _with_table(rng, np.vstack([plate, cup]), np.repeat([0, 1], [1200, 300]))
    kept, out = leave_out_non_objects(cloud, labels, 0.35)
    assert (kept[:1200] == -1).all() and (kept[1200:1500] == 1).all() and "longer than 45 cm" in out[0]["why"]


def test_an_arm_beside_a_pile_rests_on_nothing():
    rng = np.random.default_rng(2)
    cup = _box(rng, [-0.05, -0.05, 0.0], [0.03, 0.03, 0.10])
    arm = _box(rng, [0.035, -0.02, 0.08], [0.25, 0.02, 0.12])  # level with the cup's side, 8 cm up
    cloud, labels = _with_table(rng, np.vstack([cup, arm]), np.repeat([0, 1], 300))
    kept, out = leave_out_non_objects(cloud, labels, 0.35)
    assert (kept[:300] == 0).all() and (kept[300:600] == -1).all() and "not on the table or an object" in out[0]["why"]


def test_an_arm_standing_beside_the_table_top_is_not_on_it():
    rng = np.random.default_rng(3)
    cup = _box(rng, [-0.05, -0.05, 0.0], [0.03, 0.03, 0.10])
    arm = _box(rng, [0.33, -0.1, 0.0], [0.5, 0.1, 0.14], 600)  # past the table's edge at x = 0.3, down to z = 0
    cloud, labels = _with_table(rng, np.vstack([cup, arm]), np.repeat([0, 1], [300, 600]), half=0.3)
    kept, out = leave_out_non_objects(cloud, labels, 0.35)
    assert (kept[:300] == 0).all() and (kept[300:900] == -1).all() and "beside the table top" in out[0]["why"]
