# Defaults of every stage's config section, generated from the params dataclasses in stages/
# by `python -m pipeline.defaults --write` (do not edit by hand: edit the dataclass).
# Scene files (configs/scenes/<scene>.yaml) override these; so does `--set SECTION.KEY=VALUE`.


capture:  # read by stage `capture` (stages.capture)
  source: synthetic  # Where the views come from: render the scene, or read a real capture at `path`.
  path: ''  # Real captures: the folder (folder, colmap) or transforms.json / its folder (nerfstudio).
  width: 320  # Image width (px); real captures are resized to it, keeping their aspect.
  height: 240  # Image height (px) of synthetic renders.
  views: 24  # Number of synthetic cameras on the orbit (24-40 like a hand-held D435i sweep).
  depth_noise: false  # Synthetic: add D435-like depth noise (z^2 growth, 1 mm steps, edge dropouts).
  seed: 0  # Seeds the camera jitter and the depth noise.
  scene: ''  # Scene name, recorded (the scene files set it).
  objects: []  # Synthetic: placements [{name, x, y, yaw_deg, pose, scale, colours, fixed}] (m, deg).
  table: {}  # Synthetic: {size: [x, y] m, texture: {seed, colours: [[r, g, b], [r, g, b]]}}.
  lights: []  # Synthetic: [{pos, dir, diffuse}]; empty = one light overhead.
  cameras: {}  # Synthetic: {radius (m), elevation_deg: [lo, hi], look_at: [x, y, z]}.

klp:  # read by stage `klp` (stages.klp)
  instruction: Press the drill's trigger  # The natural-language instruction (English).
  backend: kb  # `kb`: deterministic lexicon + MiniLM neighbours over the KB; `llm`: a chat model.
  use_kb: true  # llm only: inject the KB into the prompt and repair the answer against it (False = the paper's no-KB ablation).
  llm_base_url: ''  # OpenAI-compatible API root (e.g. http://127.0.0.1:8080/v1); empty = in-process GGUF.
  llm_model: gemma-3-270m  # Model name sent to the endpoint.
  llm_api_key_env: OPENAI_API_KEY  # Environment variable that holds the endpoint's API key.
  llm_threads: 2  # CPU threads of the in-process GGUF model.

sfm:  # read by stage `sfm` (stages.sfm)
  mode: colmap  # colmap: estimate poses with pycolmap; given: use the capture's poses (robot forward kinematics or ground truth) and only triangulate points.
  matcher: auto  # Image pairs to match: all, ring neighbours (with loop closure), or auto (exhaustive up to exhaustive_max_views views).
  exhaustive_max_views: 32  # auto matcher: exhaustive matching up to this many views, sequential above.
  sequential_overlap: 8  # Sequential matcher: neighbours matched per image along the ring.
  mapper: incremental  # COLMAP incremental mapping or global (GLOMAP-style) mapping.
  intrinsics: auto  # known: the capture's K, fixed (PINHOLE); self_calibrate: COLMAP estimates one shared camera (SIMPLE_RADIAL; K keeps its pinhole part); auto: known unless the capture says its K is assumed (record intrinsics_source "assumed_...").
  min_registered_fraction: 0.8  # Fewest registered views (fraction of all) for the model to be published.
  sift_peak_threshold: 0.0066667  # SIFT peak threshold (COLMAP default 0.02/3); lower it for weak texture.
  low_texture_retry: true  # When too few views register, run once more with a third of sift_peak_threshold (more keypoints on weak texture); the record says which threshold the model came from.
  max_features: 8192  # Most SIFT features per image.
  scale_source: auto  # Metric scale from sensor depth (median depth ratio) or from the capture's camera positions (Sim(3)); auto: depth when the capture has it, else poses.
  align_to_poses: true  # With capture poses (record has_poses): fit the table frame's yaw and in-plane origin to them, so that the table frame is the robot world. Without: a fixed convention (stages/reconstruction/table.py).
  plane_threshold_m: 0.004  # RANSAC inlier distance of the table plane, metres.
  n_threads: 2  # CPU threads for feature extraction and matching (mapping is single-threaded, for reproducible output).
  exact_matching: true  # Exact nearest-neighbour SIFT matching: the same matches on every run. False: COLMAP's approximate index, faster on large captures, whose matches vary slightly from run to run on more than one thread (docs/benchmarks/sfm.md).
  seed: 0  # Seed of COLMAP's and open3d's random generators.

masks:  # read by stage `masks` (stages.masks)
  backend: builtin  # Perception backend; `oracle` (ground-truth masks) is an ablation for synthetic scenes.
  features: hse  # Feature recipe of the builtin backend: `hse` (alpha select, context-padded mask-pooled part crops, background zero) or `baseline`, the GraspSplats recipe on the same encoder (plain box crops pasted into the box, no select, no padding, no background zeroing): the "without HSE" ablation of the LSR table.
  alpha: 0.1  # Select threshold: a mask covering less than alpha of its object's box is part-level. With part_cover on, every sub-segment reaches the part level whatever alpha is; alpha then only decides which sub-segments are object-level too (drawn beneath their whole object there), so the maps barely depend on it (docs/results/parts.md, "Part cover").
  part_cover: true  # Draw the object-level sub-segments on the part level too, beneath the part-level masks (stages/perception/select.py), so large parts (handles, a valve wheel) have part-level features over their whole extent. False: the part level holds only masks with r < alpha.
  gamma: 0.4  # Context padding of part crops: the box grows to (1 + gamma) x its width and height.
  feature_stride: 4  # Feature maps are H/stride x W/stride (4 -> 80 x 60 at 320 x 240).
  head_path: data/perception/head.pt  # Builtin head weights (relative to the repository or absolute).
  head_key: c5eac2aeab367c0f  # Expected training key of the head (data/perception/head.json); empty = accept any.
  grabcut_iterations: 2  # GrabCut refinement iterations per object mask (0 = off).
  onnx_clip_image: ''  # ONNX CLIP image encoder: image [B,3,S,S] (CLIP-normalised) -> embedding [B,D].
  onnx_clip_text: ''  # ONNX CLIP text encoder: input_ids int64 [B,L] -> embedding [B,D].
  onnx_clip_tokenizer: ''  # Hugging Face tokenizer.json of that text encoder.
  onnx_sam_encoder: ''  # ONNX SAM / MobileSAM image encoder: image [1,3,1024,1024] -> image_embeddings.
  onnx_sam_decoder: ''  # ONNX SAM decoder with the official export interface (point_coords, point_labels, ...).
  onnx_yolo: ''  # ONNX YOLO detector (ultralytics export): images [1,3,S,S] -> [1,4+C,N].
  onnx_dino: ''  # ONNX DINOv2: pixel_values [1,3,H,W] (multiples of 14) -> last_hidden_state [1,1+N,C].
  n_threads: 2  # Torch / onnxruntime intra-op threads.
  seed: 0  # Seed of the RANSAC table-plane fit.

splat:  # read by stage `splat` (stages.splat)
  iterations: 1300  # Optimisation steps, one training view each (1300: the drill field's held-out PSNR is within 0.1 dB of 1500 iterations', docs/results/splat.md).
  n_threads: 2  # CPU threads for torch and numba (one is sometimes faster on a loaded machine).
  seed: 0  # Seed of every random choice (view order, initial latents, splits): fixed seed, same field.
  backend: auto  # Renderer: auto = gsplat on CUDA when installed, else the numba CPU rasteriser.
  downscale: 1  # Integer factor by which images are area-averaged before training (1 = full size).
  heldout_every: 8  # Views with index % heldout_every == 0 are held out for evaluation (0 = none).
  latent_dim: 16  # Dimension d of the per-Gaussian latent feature.
  decoder_hidden: 64  # Hidden width of the decoder MLP (latent -> hidden -> one head per feature map).
  weight_features: 0.1  # Weight of the whole latent distillation loss relative to the colour loss.
  weight_object: 1.0  # Weight of the object-level feature head (L_obj).
  weight_part: 1.0  # Weight of the part-level feature head (L_part).
  weight_background: 0.5  # Background constraint of the distilled features: weight of the squared decoded norm where a head's teacher map is zero (and of (norm - 1)^2 where it is a unit vector), relative to that head's cosine loss; 0 = cosine on covered pixels only.
  background_penalty: squared_norm  # Penalty of the decoded feature where the teacher is zero: its squared norm, or its norm (whose pull does not fade near zero).
  feature_gate: true  # Give every Gaussian a feature gate sigmoid(g_i) in [0, 1], composited like its latent, that scales the decoded object and part features: the table and empty space can then carry features that are really zero, as the teacher's are outside every mask, rather than a small decoded norm whose relevance is still high (docs/results/splat.md, session 13).
  weight_gate: 0.5  # Weight of the gate's binary cross-entropy against the teacher's coverage (cells with an object or part feature), relative to a head's cosine loss.
  weight_point: 0.5  # Weight of the point distillation, relative to a head's cosine loss on the rendered map: each sampled Gaussian on the visible surface of a view decodes its own latent, and the cosine to the teacher's feature at its projected centre is added. The query reads the Gaussians' own features, which the rendered loss constrains only as blends (benchmark LSR of "ours" 14/22 at 0, 17/22 at 0.5, docs/results/lsr.md, session 17). 0 = off.
  point_heads: all  # Heads the point distillation trains: every head, or the object head only (the one the query's first level reads for every Gaussian of the scene).
  point_samples: 4096  # Visible-surface Gaussians sampled per view for the point distillation.
  point_depth_tol_m: 0.01  # A Gaussian counts as on the visible surface where its camera depth is within this of the rendered expected depth at its centre pixel (m).
  lambda_dense: 0.5  # Weight lambda of the dense backbone (DINO-like) feature head (L_dense).
  lambda_dssim: 0.2  # Share of D-SSIM in the colour loss (3DGS: 0.2).
  background: 0.0  # Grey level (0..1) composited behind the Gaussians.
  lr_means: 0.00016  # Initial learning rate of the means, times the scene extent (m); decays 100x.
  lr_log_scales: 0.005  # Learning rate of the log scales.
  lr_quats: 0.001  # Learning rate of the quaternions.
  lr_opacity: 0.05  # Learning rate of the opacity logits.
  lr_colors: 0.01  # Learning rate of the colour logits (colour = sigmoid(logit)).
  lr_latents: 0.005  # Learning rate of the latents.
  lr_feature_gate: 0.05  # Learning rate of the feature-gate logits (as fast as the opacities': a gate must reach the saturated ends, about +-7, within the run).
  lr_decoder: 0.001  # Learning rate of the decoder MLP.
  init_opacity: 0.1  # Opacity of every initial Gaussian.
  depth_init_points: 20000  # Points back-projected from the depth maps (if given) and added to the SfM points.
  depth_init_foreground: 0.5  # Share of the depth points drawn from pixels of the masks stage's object-level masks (predicted, class-agnostic), the rest uniformly; 0 = uniform over all depth pixels.
  densify_from: 100  # First iteration of densification.
  densify_until: 1000  # Densification stops after this iteration.
  densify_every: 100  # Iterations between densify/prune rounds.
  grad_threshold: 0.0002  # Mean view-space (NDC) positional gradient above which a Gaussian is cloned or split.
  percent_dense: 0.01  # Gaussians larger than this fraction of the scene extent are split, smaller ones cloned.
  prune_opacity: 0.005  # Gaussians below this opacity are pruned.
  max_gaussians: 30000  # Densification never grows the field beyond this many Gaussians.
  ply_sh_rest: 45  # Zero f_rest_* properties in the exported PLY: 45 (degree-3 layout, SIBR-compatible) or 0.

query:  # read by stage `query` (stages.query)
  threshold: 0.7  # delta: part relevance (min-max normalised inside the tool) a Gaussian needs, in [0, 1].
  object_threshold: 0.65  # Tool relevance a Gaussian needs to belong to the tool, in [0, 1].
  temperature: 0.05  # Softmax temperature on the cosine similarities against the canonical negatives: the builtin head's own contrastive training temperature (data/perception/head.json, recipe.temperature), i.e. the similarity scale its embedding space was trained on. Its cosines to the right text are small (0.2-0.5, docs/results/parts.md), so a temperature set for CLIP-like or oracle features (0.5) leaves almost no Gaussian above the 0.65 tool threshold. Set it to your backend's scale (LERF/CLIP: 0.1-1).
  object_eps_m: 0.025  # DBSCAN neighbourhood radius of the tool's Gaussians, metres. At 0.015 the sprayer's head (trigger and nozzle) was a cluster of its own, cut from the body by a 2 cm band of 5 Gaussians, and the clutter drill's tool cluster held too little of its trigger; 0.025 on the session-18 fields: LSR 17 -> 19 of 22, present tools kept 24 -> 25 of 25, absent ones rejected 90 -> 92 of 115 (docs/results/lsr.md).
  object_min_points: 10  # DBSCAN core count of the tool's Gaussians.
  part_eps_m: 0.02  # DBSCAN neighbourhood radius of the part's Gaussians, metres.
  part_min_points: 8  # DBSCAN core count of the part's Gaussians (published: 15, for GPU splats with ~10x our Gaussians; a mug handle of our 30k-Gaussian fields has ~30).
  part_min_points_fallback: 4  # Core count of a second try when no part cluster has part_min_points: a small part the views saw little has few Gaussians (the clutter drill's trigger: 7 of its tool's 1,329, the tool's most relevant one among them), and a part the first try finds is never re-clustered (docs/results/lsr.md, session 34). 0 or >= part_min_points: no second try.
  min_opacity: 0.1  # Gaussians less opaque than this are ignored (floaters), in [0, 1].
  cluster_score: sum  # How a cluster's confidence is computed from its members' relevance.
  object_ranking: vocabulary  # How the tool's clusters are ranked. "canonical": by their relevance against the canonical negatives (LERF). "vocabulary": against those and the names of the knowledge base's other tools, so the winner is the region that prefers this tool's name to every other tool's (a lying bottle in the clutter scene scored 0.8-0.9 against the canonical negatives for every tool name and won every query). The clusters' extent is the same.
  verify_top_k: 2  # With object_ranking = vocabulary: the chosen tool cluster's Gaussians vote for the nearest of the knowledge base's tool names; unless the query's tool is among the k most voted, it counts as absent (exit 2 naming the tools the scene supports). 0: off. On the 7 benchmark scenes k = 2 keeps all 25 present tools and rejects 92 of the 115 absent ones (session-18 fields; on session-13 fields k = 1 kept 23 and rejected 102, docs/results/lsr.md).
  part_neighbours: 1  # Part-level cosines of each tool Gaussian are averaged over its this many nearest tool Gaussians (itself included) before the relevance: a Gaussian's decoded feature is noisy, its neighbours' mean less so (the AUC of "bottle head" Gaussians against the rest of the bottle rises from 0.69 to 0.92 at 32; LSR changes stay within the retraining noise, docs/results/lsr.md). 1: off (published).
  part_temperature: 0.5  # Softmax temperature of the part level (0: ``temperature``). The part relevance is min-max normalised inside the tool, so it needs no absolute scale and can keep LERF's 0.5; at the object level's 0.05 the pairwise softmax saturates: every Gaussian of the tool whose cosine to the part's name beats the canonical negatives' by ~0.1 scores near 1, and the part keeps 70-80 % of the tool (docs/results/lsr.md).
  part_peak_fraction: 0.0  # > 0: p1 is the peak of the part relevance (weighted centroid of this fraction of the tool's most relevant Gaussians, snapped to one of them), the part cluster the one holding it; 0: p1 is the centroid of the most confident part cluster (published rule).
  p1_surface_m: 0.003  # p1 snaps to the nearest part Gaussian within this distance of the part cluster's convex hull (its outer surface; the field also has Gaussians inside solid parts), metres; 0: the nearest part Gaussian of all (published).
  table_clearance_m: 0.005  # Gaussians lower than this above the table plane (table frame z = 0) are the table or below it and never part of a tool, metres. Table Gaussians next to a tool take on its features in training (their pixels carry no feature target) and would join its cluster.
  text_prompts: ensemble  # How the tool's and the part's names become query vectors (the other tools' names too): "ensemble": the mean embedding of the name's phrases in the perception vocabulary (stages/perception/prompts.py; text-to-part retrieval among part names on held-out scenes 0.884 -> 0.965, docs/results/parts.md); "canonical": the name's text alone ("drill button"). The canonical negatives are encoded as they are.
  part_negatives: siblings  # Negatives of the part level: "canonical" (LERF: "object", "things", ...) or "siblings": those and the names of the tool's other parts in the perception vocabulary, so the part level picks, as the text-to-part retrieval does (among part names), the part whose name fits best. Benchmark LSR on the session-8 fields: 10/22 with either; with the ensemble text prompts 10/22 (siblings) and 9/22 (canonical), docs/results/lsr.md.

frame:  # read by stage `frame` (stages.frame)
  rule: task_topology  # task_topology: the paper's (kappa, tau) rules; gaussian_normal: the ablation "without local frame" (z from the normal of the Gaussian at p1, as the published code does).
  neighbourhood_m: 0.04  # Radius around p1 of the tool points used for local fits (normals, signs), metres.
  handle_neighbourhood_m: 0.06  # Radius around p1 whose major axis orthogonal to z is a press grasp's handle axis, m.
  plane_threshold_m: 0.003  # RANSAC plane inlier distance, metres.
  cylinder_threshold_m: 0.003  # RANSAC cylinder inlier distance to the surface, metres.
  line_threshold_m: 0.01  # RANSAC line inlier distance of rod axes, metres.
  iterations: 150  # RANSAC iterations of every fit.
  slab_tolerance_m: 0.005  # Below this offset of the tool's centroid along a normal the tool is a thin slab at p1 and "inward" means downward, metres.
  min_cylinder_inliers: 0.4  # Inlier fraction under which a knob's axis falls back to its least-variance axis.
  max_fit_points: 4000  # Point sets are subsampled to at most this many points before fitting.
  seed: 0  # RANSAC seed.
  hold_from_behind: true  # Hold of a standing part: p1 moves to the part's middle height and round to its back (a flat part's narrow end away from the rest of the tool; a round part's side away from the tool's bulk: the palm behind a drill's grip) before the radial z; False: radial at the queried p1.
  upright_rod_deg: 20.0  # Hold of a standing rod whose fitted axis is within this many degrees of the table normal: the axis is the normal (a body standing on its base; the line fits of the bottle's and the sprayer's Gaussians are 8-13 deg off it); 0: the fitted axis.
  top_percentile: 95.0  # Hold of a rod lying on the table (approached from above): p1 moves to the part's Gaussian within half the neighbourhood of the vertical line through the queried p1 at this percentile of height; 100: the highest one, which a single stray Gaussian decides (the umbrella scene's hammer: 1 cm above its handle's top, an LSR miss).
  lying_handle_from_above: true  # Hold of a handle lying on the table (axis within 30 deg of horizontal): p1 moves to the middle of the part and onto its top, so the radial z points down and the hand comes from above (the table scoop); False: radial at the queried p1, which from the handle's side sends the hand along the table top (the clutter's pliers: p3 1 cm under it).
  lying_hold_toward_centroid: true  # Hold of a rod or handle lying on the table: p1 moves along the part to the point of its extent nearest the tool's centroid (at least lying_hold_end_margin_m inside its ends), where the tool's weight turns it least in the hand; False: the middle of the part. Ground-truth keypoint holds of the library cases, 10 trials: hammer 0.1 -> 0.5, flashlight 0.8 -> 0.9, umbrella 0.0 -> 0.1 (docs/results/sim.md, session 34).
  lying_hold_end_margin_m: 0.02  # How far inside the lying part's ends (5th / 95th percentile along it) p1 stays, metres.
  click_centre: true  # Click of a surface (a mouse button): p1 moves to the middle of the part's extent in the frame's x-y plane and onto its surface there (FrameFitParams.click_centre; docs/results/sim.md, session 32); False: the queried p1.
  open_at_centre: true  # Open of a knob: p1 moves onto the rotation axis through the part cluster's centroid, at the part's outer face: the middle of the cap or wheel the twist turns, on its surface (FrameFitParams.open_at_centre; docs/results/sim.md, session 32); False: the queried p1, a surface Gaussian.
  press_face_fraction: 0.35  # Press of a handle: p1 moves to the centroid of this fraction of the part's Gaussians furthest along z (the trigger face the finger pulls back), then along x onto the plane through the tool's centroid (a trigger sits on its tool's plane of symmetry; the part's Gaussians lean to the side the views saw best); 0: p1 as queried. The calibrated press placement takes p1 at the trigger's centre (docs/results/lsr.md: 16 mm off it the default drill held 0 of 10 trials).
  template_max_tilt_deg: 15.0  # Largest turn of the hand template about the frame's x axis through p1 that keeps p2 and p3 out of the tool (stages/geometry/clearance.py), degrees; 0 = the template as the frame places it. The turn tilts z and y by the same angle (LSR allows 25 deg).
  template_tilt_step_deg: 1.0  # Step of that turn's search, degrees: the smallest turn that clears is taken. At 5 deg a 2 mm overlap of the default drill's template turned the hand by 5 deg, and the calibrated press then failed in simulation (docs/results/lsr.md, session 19).
  template_clearance_m: 0.001  # p2 or p3 deeper than this inside the tool (the local convex hull of its Gaussians within 5 cm) counts as inside, metres. The Gaussians lie about 3 mm inside the surface (docs/results/lsr.md, session 23), so 2 mm here let the clutter drill's press keep p2 5.7 mm inside the mesh (LSR allows 5); 1 mm turns that template 1 deg more (session 25).
  template_enclosure_depth_m: 0.001  # p2 or p3 deeper than this in that local hull counts as inside only if the rays from it meet the tool's Gaussians (within template_enclosure_tube_m) or the table, all but template_enclosure_open_fraction of them; else it lies in a concavity the hull fills (the crook between a spray bottle's trigger and its body, 1-2 cm deep in the hull; the one between a drill's grip and trigger, 1-3 mm) and counts as outside, metres; None: the hull alone (before session 27: the sprayer's press kept p2 1 cm inside its body). Until session 33 5 mm, with any one open ray a concavity: the default drill's p2 then counted its 1-3 mm crook as solid and a point 11.7 mm inside the grip, where one ray of 128 slipped out, as open (docs/results/lsr.md).
  template_enclosure_tube_m: 0.008  # A ray meets the tool where it passes within this distance of a Gaussian centre, m: wider than the spacing of a tool's Gaussians, so that a face the views barely saw (the top of a spray bottle's body under its head) still closes. At 6 mm the sprayer's p2 kept 5-6 mm inside that face; at 10 mm the oracle's lying sprayer no longer clears its crook (docs/results/lsr.md, session 27).
  template_enclosure_open_fraction: 0.05  # A point lies in a concavity when more than this fraction of the enclosure test's 128 rays leave without meeting the tool; 0: any one ray (before session 33). On the session-32 fields a point inside a grip lets 0-3 % out, the drill's crook 7-30 %, the sprayer's 23-32 %.
  feasible_part: true  # When no turn clears the template off the tool at the query's part cluster (p2 or p3 still deeper than template_clearance_m), the query's other part clusters are tried, most confident first, and the first whose template clears is taken: a region the hand cannot take in the task's grasp is not the part to use (the spray bottle scene's field calls a patch of the body "button" more confidently than the trigger, docs/results/lsr.md, session 27). False: the query's part cluster only (published).
  table_clearance_m: 0.02  # p2 and p3 must lie this far above the table top (z = 0 of the table frame), else the template turns as for the tool (template_max_tilt_deg), metres: the palm heel and the little finger are 2-3 cm thick.

grasp:  # read by stage `grasp` (stages.grasp)
  pregrasp_offset_m: 0.1  # Pre-grasp wrist pose: backed off along the approach axis (-z) by this much, metres.
  check_reachability: true  # Solve the Panda's IK to the pre-grasp and grasp poses (False: floating hand only).
  base_xyz_m: [-0.55, 0.0, 0.0]  # Position of the Panda's base in the table frame, metres.
  base_yaw_rad: 0.0  # Yaw of the Panda's base about table z, radians.
  mount_xyz_m: [0.0, 0.0, 0.0]  # Origin of the hand's base frame in the panda_hand flange frame, metres.
  mount_rpy_rad: [3.141592653589793, 0.0, 0.0]  # Orientation of the hand's base frame in the flange frame (roll, pitch, yaw), radians: the default turns the hand's fingers (its base -z) along the flange's +z.
  ik_iterations: 200  # Damped least-squares iterations per IK start.
  ik_restarts: 4  # Extra random IK starts (fixed seed) after the home posture.
  position_tol_m: 0.002  # IK position residual under which a pose counts as reachable, metres.
  rotation_tol_rad: 0.02  # IK rotation residual under which a pose counts as reachable, radians.

sim:  # read by stage `sim` (stages.sim)
  mount: floating  # floating: mocap hand base; franka: the same path, and a Panda (Pinocchio IK) with the hand on its flange must reach each of its waypoints (a check of the verdict).
  franka_base_xyz_m: [-0.55, 0.0, 0.0]  # mount=franka: the Panda's base in the table frame, metres.
  franka_base_yaw_rad: 0.0  # mount=franka: the Panda base's yaw about table z, radians.
  wrist: library  # rigid: the hand base follows its path exactly (a mocap body; a path below the table top goes through it, which the verdict's table check fails); impedance: an arm's Cartesian impedance (2000 N/m, 20 N m/rad, stages.hand.model.WristImpedance) pulls it along, and contacts push it off; library: each grasp with the mount its library placement works with (data/grasps/library.yaml `wrist`; docs/results/sim.md, session 30).
  seed: 0  # Seed of anything random in the execution (the rollout itself is deterministic).
  timestep: 0.002  # MuJoCo timestep, seconds (contacts are tuned for 2 ms).
  friction: 0.75  # Sliding friction of hand, table and object geoms: the middle of the FSR trials' U(0.5, 1.0). At 0.85 and above the upright drill, held at the nominal pose with the ideal press grasp, slides out of the hand in the lift (docs/results/sim.md).
  hold_s: 2.0  # Duration of the hold check, seconds.
  lift_m: 0.15  # Lift height of the hand, metres (the hold check needs >= 0.10 m of object rise).
  pregrasp_offset_m: 0.1  # Pre-grasp distance back along the approach axis, metres.
  gravity_test: true  # Apply gravity from six directions after the hold (DexGraspNet protocol: the lifted one, its reverse and the four orthogonal to it).
  render: true  # Render the six-phase strip phases.png.
  open_support: true  # Open of a free tool (a bottle): the tool is held in place while the hand turns the cap, as the other hand or a clamp would (stages.hand.execute.SimExecParams.open_support; the record's `supported`); False: the tool stands free and turns with the cap.
