# @package _global_
# Table 7.1 (§7.2.3): remeshing error after remeshing twice (IR -> SR -> IR) and Hausdorff x |V_IR|,
# ours beside the thesis and the original authors' SR meshes. Built by workflow/rules/remesh.smk
# (target `table_7_1`); per-shape pipeline settings are conf/remesh/<config>.yaml.
remesh:
  table:
    template_frame: 0      # remeshed frame; the SR mesh is transferred to all frames (§6.2.4)
    gallop_template: reference  # GALLOP: remesh the reference pose (as the authors' "proj2ref" template), or "frame"
    frame_stride: 1        # evaluate every k-th frame
    gallop:                # shape -> conf/remesh/<config>
      horse: gallop_horse
      camel: gallop_camel
      elephant: gallop_elephant
    beams:
      config: beams
      components: null     # null: every BEAMS component
    notes:
      - "Vertex-wise error: RecErr (eq. 8.1, sum over irregular vertices of squared distances) per frame after IR -> SR -> IR with the template parametrization, meshes in [-1, 1]; mean ± std and median over frames."
      - "Hausdorff: d_H(M_IR, M_SR) per frame (Euclidean distance of vertices to the other surface, both ways) x |V_IR|, mean over frames."
      - "GALLOP template: the reference pose (<animal>-gallop-reference.obj); the SR mesh reaches the 48 frames through its barycentric parametrization. BEAMS: frame 0 (undeformed)."
      - "Authors' SR: the original CoSMA SR frames (shared/data/gallop/semiregular), parametrized back by projecting the irregular reference pose onto their SR template of it (..._proj2ref_igl.obj), the same procedure as ours; their frames and the irregular frames come from different sources (SOURCES.md), which may add to their error."
      - "BEAMS (stand-in for TRUCK/YARIS): component-wise values averaged."
