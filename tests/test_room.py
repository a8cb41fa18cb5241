"""Room maps, floor <-> camera geometry and calibration (ospace_lib.room)."""

import cv2
import numpy as np
import pytest

from ospace_lib.datasets import seq_split
from ospace_lib.room import (
    KINDS, PALETTE, Camera, Room, RoomItem, calibrate_camera, cocktail_party_room, map_pixel_to_floor,
    map_shape, occupancy_counts, occupancy_items, polygon_mask, render_camera_view, render_checkerboard_views,
    render_map,
)

EXTENT = (0.0, 0.0, 5.0, 6.0)  # Cocktail Party: 5 m x 6 m
K = np.array([[360.0, 0.0, 320.0], [0.0, 360.0, 240.0], [0.0, 0.0, 1.0]])
DIST = np.array([-0.25, 0.06, 0.001, -0.001, 0.0])


def ceiling_camera(dist=None):
    """A camera 3 m up, 2 m behind the y = 0 edge, looking down into the room at an angle."""
    return Camera.look_at((2.5, -2.0, 3.0), (2.5, 3.5, 0.0), K, (640, 480), dist=dist)


def room_grid(n=(26, 31)):
    xs, ys = np.linspace(0, 5, n[0]), np.linspace(0, 6, n[1])
    return np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)


# --- camera geometry ------------------------------------------------------------------


@pytest.mark.parametrize("dist", [None, DIST], ids=["pinhole", "distorted"])
def test_floor_pixel_floor_round_trip_below_1mm(dist):
    cam = ceiling_camera(dist)
    xy = room_grid()
    uv = cam.project_floor(xy)
    w, h = cam.image_size
    assert np.all(np.isfinite(uv))
    assert np.all((uv >= 0) & (uv <= [w - 1, h - 1])), "the whole room must be in view"
    back = cam.pixels_to_floor(uv)
    err = np.linalg.norm(back - xy, axis=1)
    assert err.max() < 1e-3


def test_floor_homography_is_K_r1_r2_t_and_matches_projectPoints():
    cam = ceiling_camera()
    R = cv2.Rodrigues(cam.rvec.reshape(3, 1))[0]
    H = cam.floor_homography()
    np.testing.assert_allclose(H, K @ np.column_stack([R[:, 0], R[:, 1], cam.tvec]))
    xy = room_grid((6, 7))
    q = (H @ np.column_stack([xy, np.ones(len(xy))]).T).T
    np.testing.assert_allclose(q[:, :2] / q[:, 2:], cam.project_floor(xy), atol=1e-9)
    assert np.all(q[:, 2] > 0)  # the third component is the depth in front of the camera


def test_look_at_puts_eye_at_centre_and_target_at_principal_point():
    cam = ceiling_camera(DIST)
    np.testing.assert_allclose(cam.center, [2.5, -2.0, 3.0], atol=1e-12)
    np.testing.assert_allclose(cam.project([[2.5, 3.5, 0.0]])[0], K[:2, 2], atol=1e-9)
    # image "down" is world down: a point above the target appears higher (smaller v)
    assert cam.project([[2.5, 3.5, 1.0]])[0, 1] < 240
    # x to the right (camera looks along +y, z up)
    assert cam.project([[3.0, 3.5, 0.0]])[0, 0] > 320
    with pytest.raises(ValueError, match="parallel"):
        Camera.look_at((0, 0, 3), (0, 0, 0), K, (640, 480))


def test_pixels_above_the_horizon_have_no_floor_point():
    cam = ceiling_camera()
    out = cam.pixels_to_floor([[320.0, 0.0], [320.0, 479.0]])
    assert np.isnan(out[0]).all() and np.isfinite(out[1]).all()
    assert np.isnan(cam.project([[2.5, -5.0, 3.0]])).all()  # behind the camera


def test_map_camera_map_round_trip_and_warpPerspective_equivalence():
    room = Room.walled(EXTENT).with_items(RoomItem.rectangle("table", 1, 2, 2, 3))
    m = render_map(room, 32)
    for dist in (None, DIST):
        cam = ceiling_camera(dist)
        view = render_camera_view(cam, m, EXTENT, 32)
        assert view.shape == (480, 640, 3) and view.dtype == np.uint8
        back = cam.warp_to_map(view, EXTENT, 32)
        assert back.shape == m.shape
        close = np.abs(back.astype(int) - m.astype(int)).max(axis=2) <= 20
        assert close.mean() > 0.9
        # the table's centre comes back as table
        r, c = int(2.5 * 32), int(1.5 * 32)
        assert tuple(back[r, c]) == PALETTE["table"]
    cam = ceiling_camera()
    M = cam.floor_homography() @ map_pixel_to_floor(EXTENT, 32)
    wp = cv2.warpPerspective(m, M, cam.image_size)
    view = render_camera_view(cam, m, EXTENT, 32)
    assert np.abs(wp.astype(int) - view.astype(int)).max() <= 1


# --- calibration -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def views():
    return render_checkerboard_views(ceiling_camera(DIST), pattern_size=(9, 6), square=0.05, n_views=12, seed=0)


def test_checkerboard_views_are_deterministic(views):
    again = render_checkerboard_views(ceiling_camera(DIST), n_views=2, seed=0)
    assert all(np.array_equal(a, b) for a, b in zip(again.images, views.images[:2]))
    assert views.images[0].shape == (480, 640) and views.images[0].dtype == np.uint8
    assert len(views.rvecs) == len(views.tvecs) == 12


def test_calibration_recovers_intrinsics(views):
    cal = calibrate_camera(views.images, (9, 6), 0.05)
    assert cal.rms < 0.5
    assert abs(cal.K[0, 0] / K[0, 0] - 1) < 0.01
    assert abs(cal.K[1, 1] / K[1, 1] - 1) < 0.01
    assert np.allclose(cal.K[:2, 2], K[:2, 2], atol=3.0)
    assert abs(cal.dist[0] - DIST[0]) < 0.03
    assert cal.image_size == (640, 480) and len(cal.rvecs) == 12
    # the recovered pose of a view matches the pose that rendered it (up to the board's symmetry)
    t_true = np.linalg.norm(views.tvecs[0])
    assert abs(np.linalg.norm(cal.tvecs[0]) - t_true) < 0.05 * t_true


def test_calibration_names_the_view_without_corners(views):
    imgs = list(views.images[:4])
    imgs[2] = np.full_like(imgs[2], 128)
    with pytest.raises(ValueError, match="view 2"):
        calibrate_camera(imgs, (9, 6), 0.05)
    with pytest.raises(ValueError, match="at least 3"):
        calibrate_camera(views.images[:2], (9, 6), 0.05)


# --- maps --------------------------------------------------------------------------------


def test_render_map_convention_and_palette():
    room = Room.empty((0.0, 0.0, 5.0, 6.0)).with_items(RoomItem.rectangle("table", 1.0, 0.5, 2.0, 1.0))
    img = render_map(room, px_per_m=10)
    assert img.shape == (60, 50, 3) and img.dtype == np.uint8
    table = np.all(img == PALETTE["table"], axis=2)
    expected = np.zeros((60, 50), bool)
    expected[5:10, 10:20] = True  # rows: y in [0.5, 1.0); columns: x in [1.0, 2.0)
    assert np.array_equal(table, expected)
    assert np.all(img[~expected] == PALETTE["floor"])
    assert set(KINDS) <= set(PALETTE) and "floor" in PALETTE
    assert len({PALETTE[k] for k in PALETTE}) == len(PALETTE)  # every kind its own colour


def test_render_map_shape_rounds_and_offsets_extent():
    assert map_shape((1.0, -2.0, 3.0, 1.0), 32) == (96, 64)
    room = Room.empty((1.0, -2.0, 3.0, 1.0)).with_items(RoomItem.rectangle("door", 1.0, -2.0, 1.5, -1.0))
    img = render_map(room, 32)
    door = np.all(img == PALETTE["door"], axis=2)
    assert door[:32, :16].all() and door.sum() == 32 * 16


def test_render_map_flip_equivariance():
    room = Room.walled(EXTENT, 0.25).with_items(
        RoomItem.rectangle("table", 1.0, 2.0, 2.5, 3.0),
        RoomItem.rectangle("door", 0.0, 4.0, 0.25, 5.0),
        RoomItem.rectangle("obstacle", 3.5, 0.5, 4.5, 1.5),
        *occupancy_items([[1.2, 1.3], [4.0, 5.0]], EXTENT),
    )
    img = render_map(room, 32)
    assert np.array_equal(render_map(room.flipped(True, False), 32), img[:, ::-1])
    assert np.array_equal(render_map(room.flipped(False, True), 32), img[::-1])
    assert np.array_equal(render_map(room.flipped(True, True), 32), img[::-1, ::-1])
    assert np.array_equal(render_map(room.flipped(False, False), 32), img)
    # flipped twice is the room itself
    twice = room.flipped(True, True).flipped(True, True)
    assert all(np.allclose(a.polygon, b.polygon) for a, b in zip(twice.items, room.items))


def test_polygon_mask_of_a_triangle_is_mirror_symmetric():
    tri = RoomItem("obstacle", [[3.0, 4.0], [4.0, 4.5], [3.5, 5.5]])
    a = polygon_mask(tri.flipped(EXTENT, True, False).polygon, EXTENT, 32)
    assert np.array_equal(a, polygon_mask(tri.polygon, EXTENT, 32)[:, ::-1])


def test_walled_room():
    room = Room.walled(EXTENT, 0.1)
    assert len(room.items_of("wall")) == 4 and room.width == 5.0 and room.height == 6.0
    img = render_map(room, 10)
    wall = np.all(img == PALETTE["wall"], axis=2)
    assert wall[0].all() and wall[-1].all() and wall[:, 0].all() and wall[:, -1].all()
    assert not wall[1:-1, 1:-1].any()


# --- occupancy -----------------------------------------------------------------------


def test_occupancy_items_hand_case():
    extent = (0.0, 0.0, 2.0, 1.0)  # 4 x 2 cells of 0.5 m
    pos = np.array([[0.1, 0.1], [1.2, 0.7], [1.3, 0.6], [2.0, 1.0]])  # the last one sits on the far corner
    counts = occupancy_counts(pos, extent, 0.5)
    assert counts.tolist() == [[1, 0, 0, 0], [0, 0, 2, 1]]
    items = occupancy_items(pos, extent, cell=0.5, min_count=1)
    boxes = [tuple(np.r_[it.polygon.min(axis=0), it.polygon.max(axis=0)]) for it in items]
    assert boxes == [(0.5, 0.0, 1.0, 0.5), (1.0, 0.0, 1.5, 0.5), (1.5, 0.0, 2.0, 0.5),
                     (0.0, 0.5, 0.5, 1.0), (0.5, 0.5, 1.0, 1.0)]
    assert all(it.kind == "unvisited" for it in items)
    two = occupancy_items(pos, extent, cell=0.5, min_count=2)
    assert len(two) == 7  # only the cell with two positions is visited
    assert len(occupancy_items(np.zeros((0, 2)), extent, 0.5)) == 8
    # positions outside the extent fall in no cell
    assert occupancy_counts([[5.0, 5.0], [-0.1, 0.2]], extent, 0.5).sum() == 0
    # an extent that is not a whole number of cells: the last cells are cut at the extent
    cut = occupancy_items(np.zeros((0, 2)), (0.0, 0.0, 1.2, 0.5), cell=0.5)
    assert len(cut) == 3 and np.isclose(cut[-1].polygon[:, 0].max(), 1.2)


def test_cocktail_party_room_from_training_frames(cocktail):
    split = seq_split(len(cocktail.frames))
    train = cocktail.frames[split["train"]]
    room = cocktail_party_room(train, cocktail.extent)
    assert room.extent == (0.0, 0.0, 5.0, 6.0)
    assert len(room.items_of("wall")) == 4
    unvisited = room.items_of("unvisited")
    assert 0 < len(unvisited) < 120
    pos = np.concatenate([f.xy for f in train])
    for it in unvisited:
        lo, hi = it.polygon.min(axis=0), it.polygon.max(axis=0)
        assert not np.any(np.all((pos >= lo) & (pos < hi), axis=1)), "a training position lies in an unvisited cell"
    # only training frames count: a cell visited in the test frames alone stays unvisited
    test_pos = np.concatenate([f.xy for f in cocktail.frames[split["test"]]])
    only_test = (occupancy_counts(test_pos, cocktail.extent) > 0) & (occupancy_counts(pos, cocktail.extent) == 0)
    assert only_test.any()
    j, i = np.argwhere(only_test)[0]
    box = (i * 0.5, j * 0.5, (i + 1) * 0.5, (j + 1) * 0.5)
    boxes = {tuple(np.r_[it.polygon.min(axis=0), it.polygon.max(axis=0)]) for it in unvisited}
    assert box in boxes
    # the map depends on which positions were seen, not on the order of the frames; adding
    # the test frames (moved a little) would change it
    again = cocktail_party_room(list(train)[::-1], cocktail.extent)
    assert np.array_equal(render_map(again), render_map(room))
    moved = [f.replace(xy=f.xy + 0.3) for f in cocktail.frames[split["test"]]]
    everything = cocktail_party_room(list(train) + moved, cocktail.extent)
    assert len(everything.items_of("unvisited")) < len(unvisited)
    with pytest.raises(ValueError, match="not a whole Dataset"):
        cocktail_party_room(cocktail, cocktail.extent)


# --- input validation -------------------------------------------------------------


@pytest.mark.parametrize("extent", [(0, 0, 0, 6), (0, 0, 5, -1), (0, 0, 5), (0, 0, np.nan, 6), "room"])
def test_degenerate_extent_raises(extent):
    with pytest.raises(ValueError):
        Room(extent)
    with pytest.raises(ValueError):
        occupancy_items(np.zeros((1, 2)), extent)


def test_invalid_inputs_raise():
    with pytest.raises(ValueError, match="non-finite"):
        occupancy_items([[1.0, np.nan]], EXTENT)
    with pytest.raises(ValueError, match="shape"):
        occupancy_items(np.zeros((4, 3)), EXTENT)
    with pytest.raises(ValueError, match="min_count"):
        occupancy_items(np.zeros((1, 2)), EXTENT, min_count=0)
    with pytest.raises(ValueError, match="cell"):
        occupancy_items(np.zeros((1, 2)), EXTENT, cell=0)
    with pytest.raises(ValueError, match="kind"):
        RoomItem("sofa", [[0, 0], [1, 0], [1, 1]])
    with pytest.raises(ValueError, match="zero area"):
        RoomItem("table", [[0, 0], [1, 1], [2, 2]])
    with pytest.raises(ValueError, match="shape"):
        RoomItem("table", [0, 0, 1, 1, 2])
    with pytest.raises(ValueError):
        Room(EXTENT, items=["table"])
    with pytest.raises(ValueError, match="px_per_m"):
        render_map(Room.empty(EXTENT), px_per_m=-1)
    with pytest.raises(ValueError, match="thickness"):
        Room.walled(EXTENT, 3.0)
    cam = ceiling_camera()
    with pytest.raises(ValueError, match="non-finite"):
        cam.pixels_to_floor([[1.0, np.nan]])
    with pytest.raises(ValueError, match="shape"):
        cam.project_floor(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="shape"):
        cam.project(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="K"):
        Camera(K=np.eye(2), rvec=np.zeros(3), tvec=np.zeros(3), image_size=(640, 480))
    with pytest.raises(ValueError, match="dist"):
        Camera(K=K, dist=[0.1, 0.2], rvec=np.zeros(3), tvec=np.zeros(3), image_size=(640, 480))
    with pytest.raises(ValueError, match="image_size"):
        Camera(K=K, rvec=np.zeros(3), tvec=np.zeros(3), image_size=(640, 0))
    with pytest.raises(ValueError, match="image_size"):
        cam.warp_to_map(np.zeros((10, 10), np.uint8), EXTENT)
    with pytest.raises(ValueError, match="needs"):
        render_camera_view(cam, np.zeros((10, 10, 3), np.uint8), EXTENT, 32)
    with pytest.raises(ValueError, match="pattern_size"):
        render_checkerboard_views(cam, pattern_size=(1, 6))
    with pytest.raises(ValueError, match="training frames"):
        cocktail_party_room([], EXTENT)
