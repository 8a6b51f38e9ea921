"""Trilinear interpolation of grid fields to a parcel's position: the stencils and their
fold at walls, shared by the deposit (``solver.interphase``, whose ``Interphase`` holds the
fields and inherits these functions) and by every solids model's push.

* ``interp_cell``: the cell-centred stencil; a corner outside the vessel folds onto the
  parcel's own cell (the mirror rule of the deposit, of which this is the transpose).
* ``interp_faces``: the gas's face data (``Interphase.face_at_cells``, each cell's mean of
  its two faces of each axis) from the cell centres, so that it is the transpose of the
  deposit's face sums; with the gas fraction, in the same corner loop.
* ``interp_face_field``: a face field of one axis trilinearly about the faces; a corner face
  outside the gas folds onto the own cell's face on the same side. ``interp_face_vector``:
  the three axes' at once (the packing correction velocity, whose divergence within a cell
  is then the grid's).
* In a deep cell (``GasFields.deep``: the cell and its 26 neighbours are gas, none across
  a periodic face) no corner can fold, and the corners are indexed unchecked. The hot
  stencils (``interp_cell``, ``interp_faces``, ``interp_face_vector``, and the deposits'
  ``Interphase._deposit_corners`` and ``_add_volume_corners``) test the depth once and run
  a loop compiled for each case (``corner``'s ``fold``), so the deep loop has no branch at
  all: at 1e6 parcels the packing correction went from 90 / 92 to 74 / 71 ms a step and the
  deposit from 35 / 41 to 29 / 24 ms, the push unchanged (two alternating pairs, kernel
  profiler, 2026-12-25, README "Solver"). Each copy contracts its multiply-adds in its
  own way: the two paths agree to a few ulps, not bit for bit. ``corner_cell`` (and
  ``face_fold``) still test the depth at each corner, for the stencils off the hot path.
* ``interp_face_vector`` reads each axis's face stencil as four pairs of faces: the stencil
  of axis a spans one layer of faces along a (the own cell's two faces), so each pair is the
  lower and upper face of one column across a, with one weight for both (a run-time loop
  over the four: unrolled, with the folds, the kernel took 25 s to compile against 3), each
  face folded as the loop's corners are. The same faces and weights as
  ``interp_face_field``'s run-time loop over eight corners, in another order (equal to f32
  rounding, not bit for bit), at 1.5x its speed: the three loops took the packing
  correction (``_correct``) half its time, 40 of 86 ms at 1e6 parcels (24 -> 16 ms for the
  three interpolations, 2026-12-24, README "Solver").
"""
import taichi as ti

f32, f64 = ti.f32, ti.f64


@ti.data_oriented
class Interpolation:
    """A mixin of ``Interphase``: needs its grid ``g``, ``eps_s``, ``vol_v``, ``face_at_cells``
    and ``face_columns``."""

    @ti.func
    def own_cell(self, x):
        g = self.g
        i = ti.Vector([0, 0, 0])
        for b in ti.static(range(3)):
            i[b] = ti.min(ti.max(ti.cast(ti.floor((x[b] - g.origin[b]) / g.h[b]), ti.i32), 0), g.shape[b] - 1)
        return i

    @ti.func
    def cell_lower(self, I):
        """The lower corner of cell I (m, f64)."""
        g = self.g
        lo = ti.Vector([0.0, 0.0, 0.0])
        for b in ti.static(range(3)):
            lo[b] = g.origin[b] + ti.cast(I[b], f64) * g.h[b]
        return lo

    @ti.func
    def stencil_base(self, x, a: ti.template()):
        """Lower corner and fractional position of x in the trilinear stencil of the cell
        centres (``a = -1``) or of the faces of axis ``a``: (index, fractions), unwrapped."""
        g = self.g
        i0 = ti.Vector([0, 0, 0])
        fr = ti.Vector([0.0, 0.0, 0.0])
        for b in ti.static(range(3)):
            s = (x[b] - g.origin[b]) / g.h[b] - (0.0 if b == a else 0.5)
            i0[b] = ti.cast(ti.floor(s), ti.i32)
            fr[b] = s - i0[b]
        return i0, fr

    @ti.func
    def stencil_corner(self, i0, fr, c):
        """Index and trilinear weight of corner ``c`` (0..7, bit b the upper side of axis b)
        of the stencil at ``i0``, ``fr`` (``stencil_base``). ``c`` is a run-time value: the
        corner loops are loops, not eight inlined copies (a model's kernels build 1.7x faster;
        the deposit runs some 5-10 % slower, the push as fast: README, "Solver")."""
        J = i0
        wgt = 1.0
        for b in ti.static(range(3)):
            up = (c >> b) & 1
            J[b] += up
            wgt *= fr[b] if up else 1.0 - fr[b]
        return J, wgt

    @ti.func
    def corner_cell(self, i0, fr, own, c):
        """Cell and trilinear weight of corner c (0..7) of the cell-centred stencil
        ``i0``, ``fr`` (``stencil_base(x, -1)``); a corner outside the gas folds onto ``own``.
        In a deep cell (``GasFields.deep``: no corner can be outside) the corner is its own
        index, unchecked."""
        J, wgt = self.stencil_corner(i0, fr, c)
        K = J
        if self.g.deep[own] == 0:
            K = self._fold_cell(J, own)
        return K, wgt

    @ti.func
    def corner(self, i0, fr, own, c, fold: ti.template()):
        """``corner_cell`` with the depth test made once for the whole stencil by the caller
        (module docstring): ``fold`` False in a deep cell, True elsewhere."""
        J, wgt = self.stencil_corner(i0, fr, c)
        if ti.static(fold):
            J = self._fold_cell(J, own)
        return J, wgt

    @ti.func
    def _fold_cell(self, J, own):
        """Cell J of a stencil about a point of cell ``own``, or ``own`` where J is outside the
        gas (wrapped on a periodic axis)."""
        g = self.g
        Kw, inside = g.wrap_cell(J)
        if not inside or g.fluid[Kw] == 0:
            Kw = own
        return Kw

    @ti.func
    def interp_cell(self, fld: ti.template(), x, own):
        val = 0.0
        if self.g.deep[own] == 1:
            val = self._interp_cell(fld, x, own, False)
        else:
            val = self._interp_cell(fld, x, own, True)
        return val

    @ti.func
    def _interp_cell(self, fld: ti.template(), x, own, fold: ti.template()):
        i0, fr = self.stencil_base(x, -1)
        val = 0.0
        for c in range(8):
            J, wgt = self.corner(i0, fr, own, c, fold)
            val += wgt * fld[J]
        return val

    @ti.func
    def mean_solids_velocity(self, x, own):
        """Volume-weighted mean solids velocity at x (trilinear, consistent with eps_s)."""
        i0, fr = self.stencil_base(x, -1)
        num = ti.Vector([0.0, 0.0, 0.0])
        den = 0.0
        for c in range(8):
            J, wgt = self.corner_cell(i0, fr, own, c)
            num += wgt * self.vol_v[J]
            den += wgt * self.eps_s[J]
        res = ti.Vector([0.0, 0.0, 0.0])
        if den > 0.0:
            res = num / den
        return res

    @ti.func
    def interp_faces(self, x, own):
        """The face data at x: row a holds gas velocity, pressure gradient and (with
        ``stress_gradient``) solid-stress gradient along axis a (f32), the trilinear
        interpolation of ``face_at_cells`` (each cell's mean of its two faces of each axis),
        so that the transpose is the deposit's face sums (a face takes the mean of its two
        cells'); and the gas fraction at x (f64), ``interp_cell`` of ``eps_g`` read in the
        same corner loop (the same weights: what a parcel's drag reads, in one stencil)."""
        val = ti.Matrix.zero(f32, 3, self.face_columns)
        eg = 0.0
        if self.g.deep[own] == 1:
            val, eg = self._interp_faces(x, own, False)
        else:
            val, eg = self._interp_faces(x, own, True)
        return val, eg

    @ti.func
    def _interp_faces(self, x, own, fold: ti.template()):
        i0, fr = self.stencil_base(x, -1)
        val = ti.Matrix.zero(f32, 3, self.face_columns)
        eg = 0.0
        for c in range(8):
            J, wgt = self.corner(i0, fr, own, c, fold)
            val += ti.cast(wgt, f32) * self.face_at_cells[J]
            eg += wgt * self.g.eps_g[J]
        return val, eg

    @ti.func
    def face_corner(self, a: ti.template(), i0, fr, own, c):
        """Face of axis a and trilinear weight of corner c (0..7) of the face-centred stencil
        ``i0``, ``fr`` (``stencil_base(x, a)``), folded (``face_fold``)."""
        J, wgt = self.stencil_corner(i0, fr, c)
        return self.face_fold(a, J, own), wgt

    @ti.func
    def face_fold(self, a: ti.template(), J, own):
        """Face J of axis a (unwrapped) of a stencil about a point of cell ``own``: a face
        outside the gas folds onto the own cell's face on the same side; in a deep cell
        (``GasFields.deep``) none can be, and it is its own index, unchecked."""
        K = J
        if self.g.deep[own] == 0:
            K = self._fold_face(a, J, own)
        return K

    @ti.func
    def _fold_face(self, a: ti.template(), J, own):
        """``face_fold`` outside a deep cell."""
        g = self.g
        ea = ti.Vector([0, 0, 0])
        ea[a] = 1
        Kw, inside = g.wrap_face(a, J)
        valid = inside
        if inside:
            valid = g.is_fluid(Kw - ea) == 1 or g.is_fluid(Kw) == 1
        if not valid:
            Kw = own if J[a] <= own[a] else own + ea
        return Kw

    @ti.func
    def interp_face_field(self, fld: ti.template(), a: ti.template(), x, own, zero):
        """Trilinear interpolation of any face field of axis a to x (``zero`` sets the type)."""
        i0, fr = self.stencil_base(x, a)
        val = zero
        for c in range(8):
            K, wgt = self.face_corner(a, i0, fr, own, c)
            val += ti.cast(wgt, f32) * fld[K]
        return val

    @ti.func
    def interp_face_vector(self, flds: ti.template(), x, own):
        """``interp_face_field`` of the three f32 face fields ``flds`` (one per axis) at x, as
        an f32 vector: each axis's stencil as four pairs of faces (module docstring), the
        stencils' fractions found once for the three."""
        val = ti.Vector([0.0, 0.0, 0.0], dt=f32)
        if self.g.deep[own] == 1:
            val = self._interp_face_vector(flds, x, own, False)
        else:
            val = self._interp_face_vector(flds, x, own, True)
        return val

    @ti.func
    def _interp_face_vector(self, flds: ti.template(), x, own, fold: ti.template()):
        g = self.g
        val = ti.Vector([0.0, 0.0, 0.0], dt=f32)
        i0 = ti.Vector([0, 0, 0])       # the cell-centred stencil (``stencil_base(x, -1)``)
        fr = ti.Vector([0.0, 0.0, 0.0])
        along = ti.Vector([0.0, 0.0, 0.0])    # each face stencil's fraction along its axis
        low = ti.Vector([0, 0, 0])            # ... and its lower face's index along it
        for b in ti.static(range(3)):
            s = (x[b] - g.origin[b]) / g.h[b]
            low[b] = ti.cast(ti.floor(s), ti.i32)
            along[b] = s - low[b]
            i0[b] = ti.cast(ti.floor(s - 0.5), ti.i32)
            fr[b] = (s - 0.5) - i0[b]
        for a in ti.static(range(3)):
            ea = ti.Vector([0, 0, 0])
            ea[a] = 1
            b1 = ti.static((a + 1) % 3)
            b2 = ti.static((a + 2) % 3)
            for k in range(4):
                J = i0
                J[a] = low[a]
                up1 = k & 1
                up2 = k >> 1
                J[b1] += up1
                J[b2] += up2
                w = (fr[b1] if up1 else 1.0 - fr[b1]) * (fr[b2] if up2 else 1.0 - fr[b2])
                Jl = J
                Ju = J + ea
                if ti.static(fold):
                    Jl = self._fold_face(a, Jl, own)
                    Ju = self._fold_face(a, Ju, own)
                val[a] += (ti.cast(w * (1.0 - along[a]), f32) * flds[a][Jl]
                           + ti.cast(w * along[a], f32) * flds[a][Ju])
        return val
