//! The communication graph.

use crate::GraphError;
use nalgebra::DMatrix;
use petrel_core::Vec2;

/// Whether links are two-way (the paper's case) or one-way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GraphKind {
    /// a_ij = a_ji is required.
    Undirected,
    /// a_ij > 0 means agent i hears agent j; a_ji may differ.
    Directed,
}

/// A validated communication graph in compressed-row form.
#[derive(Debug, Clone, PartialEq)]
pub struct CommGraph {
    kind: GraphKind,
    row_start: Vec<usize>,
    cols: Vec<usize>,
    weights: Vec<f64>,
    leader: Vec<f64>,
}

/// Eigenvalues of L + B.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// Real parts, in nondecreasing order.
    pub real: Vec<f64>,
    /// Largest |imaginary part| (0 for an undirected graph).
    pub max_imag: f64,
}

/// Theorem 4's verdict on L̃ = L + B.
#[derive(Debug, Clone, PartialEq)]
pub struct Theorem4 {
    /// Smallest eigenvalue (real part for a directed graph).
    pub min_eigenvalue: f64,
    /// Largest eigenvalue (real part).
    pub max_eigenvalue: f64,
    /// Whether L̃ is positive definite (undirected) or has all eigenvalues in the open right
    /// half-plane (directed).
    pub positive_definite: bool,
}

impl CommGraph {
    /// The graph of the paper's Section 4: node 0 is the UAV, 1–4 the USVs, A_g as printed,
    /// B_g = diag(0, 0, 0, 0, 1) (only USV 4 hears the leader).
    ///
    /// # Panics
    /// Never: the graph is valid (a test checks it).
    pub fn paper_section4() -> Self {
        let a = vec![
            vec![0.0, 1.0, 1.0, 0.0, 1.0],
            vec![1.0, 0.0, 1.0, 1.0, 0.0],
            vec![1.0, 1.0, 0.0, 0.0, 0.0],
            vec![0.0, 1.0, 0.0, 0.0, 0.0],
            vec![1.0, 0.0, 0.0, 0.0, 0.0],
        ];
        Self::from_rows(&a, &[0.0, 0.0, 0.0, 0.0, 1.0], GraphKind::Undirected)
            .expect("the paper's graph is valid")
    }

    /// A graph from dense adjacency rows (`adjacency[i][j]` = a_ij) and leader weights b_i.
    ///
    /// # Errors
    /// See [`GraphError`]: every structural rule is checked.
    pub fn from_rows(
        adjacency: &[Vec<f64>],
        leader: &[f64],
        kind: GraphKind,
    ) -> Result<Self, GraphError> {
        let n = adjacency.len();
        if n == 0 {
            return Err(GraphError::Empty);
        }
        if let Some((row, r)) = adjacency.iter().enumerate().find(|(_, r)| r.len() != n) {
            return Err(GraphError::NotSquare {
                row,
                len: r.len(),
                expected: n,
            });
        }
        let mut edges = Vec::new();
        for (i, row) in adjacency.iter().enumerate() {
            for (j, &value) in row.iter().enumerate() {
                check_weight(i, j, value)?;
                let a_ji = adjacency[j][i];
                let asymmetric = (value - a_ji).abs() > 1e-12 * value.abs().max(a_ji.abs());
                if kind == GraphKind::Undirected && asymmetric {
                    check_weight(j, i, a_ji)?;
                    return Err(GraphError::Asymmetric {
                        i,
                        j,
                        a_ij: value,
                        a_ji,
                    });
                }
                if value > 0.0 {
                    edges.push((i, j, value));
                }
            }
        }
        Self::build(n, edges, leader, kind)
    }

    /// A graph from a list of links `(i, j, a_ij)`. For an undirected graph each link is added
    /// both ways; for a directed one it means i hears j. Repeated links add their weights.
    ///
    /// # Errors
    /// See [`GraphError`].
    pub fn from_edges(
        n: usize,
        links: &[(usize, usize, f64)],
        leader: &[f64],
        kind: GraphKind,
    ) -> Result<Self, GraphError> {
        if n == 0 {
            return Err(GraphError::Empty);
        }
        let mut edges = Vec::with_capacity(links.len() * 2);
        for &(i, j, w) in links {
            if i >= n || j >= n {
                return Err(GraphError::EdgeOutOfRange { i, j, n });
            }
            check_weight(i, j, w)?;
            if w > 0.0 {
                edges.push((i, j, w));
                if kind == GraphKind::Undirected {
                    edges.push((j, i, w));
                }
            }
        }
        Self::build(n, edges, leader, kind)
    }

    fn build(
        n: usize,
        mut edges: Vec<(usize, usize, f64)>,
        leader: &[f64],
        kind: GraphKind,
    ) -> Result<Self, GraphError> {
        if leader.len() != n {
            return Err(GraphError::LeaderLength {
                got: leader.len(),
                expected: n,
            });
        }
        for (i, &value) in leader.iter().enumerate() {
            if !(value.is_finite() && value >= 0.0) {
                return Err(GraphError::BadLeaderWeight { i, value });
            }
        }
        edges.sort_by_key(|&(i, j, _)| (i, j));
        // Merge repeated links.
        let mut merged: Vec<(usize, usize, f64)> = Vec::with_capacity(edges.len());
        for e in edges {
            match merged.last_mut() {
                Some(last) if (last.0, last.1) == (e.0, e.1) => last.2 += e.2,
                _ => merged.push(e),
            }
        }
        if let Some(&(i, _, value)) = merged.iter().find(|(i, j, _)| i == j) {
            return Err(GraphError::SelfLoop { i, value });
        }
        let mut row_start = vec![0; n + 1];
        for &(i, _, _) in &merged {
            row_start[i + 1] += 1;
        }
        for i in 0..n {
            row_start[i + 1] += row_start[i];
        }
        let graph = Self {
            kind,
            row_start,
            cols: merged.iter().map(|e| e.1).collect(),
            weights: merged.iter().map(|e| e.2).collect(),
            leader: leader.to_vec(),
        };
        graph.check_reachable()?;
        Ok(graph)
    }

    /// Every agent must be reached from the leader along links j → i (i hears j).
    fn check_reachable(&self) -> Result<(), GraphError> {
        let n = self.len();
        if self.leader.iter().all(|&b| b == 0.0) {
            return Err(GraphError::NoLeaderLink);
        }
        // Out-lists: who hears j.
        let mut hears_me: Vec<Vec<usize>> = vec![Vec::new(); n];
        for i in 0..n {
            for (j, _) in self.neighbours(i) {
                hears_me[j].push(i);
            }
        }
        let mut reached = vec![false; n];
        let mut queue: Vec<usize> = (0..n).filter(|&i| self.leader[i] > 0.0).collect();
        for &i in &queue {
            reached[i] = true;
        }
        while let Some(j) = queue.pop() {
            for &i in &hears_me[j] {
                if !reached[i] {
                    reached[i] = true;
                    queue.push(i);
                }
            }
        }
        let agents: Vec<usize> = (0..n).filter(|&i| !reached[i]).collect();
        if agents.is_empty() {
            Ok(())
        } else {
            Err(GraphError::Unreachable { agents })
        }
    }

    /// The number of agents.
    pub fn len(&self) -> usize {
        self.leader.len()
    }

    /// Always false: a graph has at least one agent.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Undirected or directed.
    pub fn kind(&self) -> GraphKind {
        self.kind
    }

    /// The number of stored links (an undirected link counts twice).
    pub fn link_count(&self) -> usize {
        self.cols.len()
    }

    /// The agents that agent `i` hears, with their weights a_ij.
    pub fn neighbours(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let range = self.row_start[i]..self.row_start[i + 1];
        self.cols[range.clone()]
            .iter()
            .copied()
            .zip(self.weights[range].iter().copied())
    }

    /// The leader weight b_i.
    pub fn leader_weight(&self, i: usize) -> f64 {
        self.leader[i]
    }

    /// The degree d_i = Σ_j a_ij.
    pub fn degree(&self, i: usize) -> f64 {
        self.neighbours(i).map(|(_, w)| w).sum()
    }

    /// The dense adjacency matrix A.
    pub fn adjacency(&self) -> DMatrix<f64> {
        let n = self.len();
        let mut a = DMatrix::zeros(n, n);
        for i in 0..n {
            for (j, w) in self.neighbours(i) {
                a[(i, j)] = w;
            }
        }
        a
    }

    /// The Laplacian L = D − A.
    pub fn laplacian(&self) -> DMatrix<f64> {
        let mut l = -self.adjacency();
        for i in 0..self.len() {
            l[(i, i)] = self.degree(i);
        }
        l
    }

    /// B = diag(b_i).
    pub fn leader_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&self.leader))
    }

    /// L̃ = L + B of Theorem 4.
    pub fn l_plus_b(&self) -> DMatrix<f64> {
        self.laplacian() + self.leader_matrix()
    }

    /// The eigenvalues of L + B, computed with faer (self-adjoint solver when undirected).
    ///
    /// # Errors
    /// When the eigenvalue iteration fails to converge.
    pub fn spectrum(&self) -> Result<Spectrum, GraphError> {
        let m = self.l_plus_b();
        match self.kind {
            GraphKind::Undirected => Ok(Spectrum {
                real: symmetric_eigenvalues(&m)?,
                max_imag: 0.0,
            }),
            GraphKind::Directed => {
                let view =
                    faer::MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols());
                let eig = view
                    .eigenvalues()
                    .map_err(|e| GraphError::Eigen(format!("{e:?}")))?;
                let mut real: Vec<f64> = eig.iter().map(|z| z.re).collect();
                real.sort_by(f64::total_cmp);
                let max_imag = eig.iter().map(|z| z.im.abs()).fold(0.0, f64::max);
                Ok(Spectrum { real, max_imag })
            }
        }
    }

    /// Theorem 4: L̃ = L + B is positive definite for a connected undirected graph with a
    /// leader link. Returns the extreme eigenvalues and the verdict.
    ///
    /// # Errors
    /// When the eigenvalue iteration fails.
    pub fn theorem4(&self) -> Result<Theorem4, GraphError> {
        let s = self.spectrum()?;
        let min_eigenvalue = s.real[0];
        Ok(Theorem4 {
            min_eigenvalue,
            max_eigenvalue: *s.real.last().unwrap_or(&min_eigenvalue),
            positive_definite: min_eigenvalue > 0.0,
        })
    }

    /// The consensus errors (22)–(23) for every agent, written into `e1` and `e2`:
    ///
    /// ```text
    /// e1_i = Σ_j a_ij ((x_i − x_j) − (δ_i − δ_j)) + b_i (x_i − x_l − δ_i)
    /// e2_i = Σ_j a_ij ((v_i − v_j) − (δ̇_i − δ̇_j)) + b_i (v_i − v_l − δ̇_i)
    /// ```
    ///
    /// The sums run over every graph node (the paper writes j ∈ Π, but its graph includes the
    /// UAV). For constant offsets pass zero `offset_rates`: that is the paper's (23). O(agents
    /// + links), no allocation.
    ///
    /// # Panics
    /// If a slice's length differs from the number of agents.
    #[allow(clippy::too_many_arguments)]
    pub fn errors(
        &self,
        positions: &[Vec2],
        velocities: &[Vec2],
        offsets: &[Vec2],
        offset_rates: &[Vec2],
        leader: (&Vec2, &Vec2),
        e1: &mut [Vec2],
        e2: &mut [Vec2],
    ) {
        let n = self.len();
        assert!(
            [
                positions.len(),
                velocities.len(),
                offsets.len(),
                offset_rates.len(),
                e1.len(),
                e2.len()
            ]
            .iter()
            .all(|&l| l == n),
            "consensus errors: every slice must have one entry per agent ({n})"
        );
        let relative = |j: usize| (positions[j] - offsets[j], velocities[j] - offset_rates[j]);
        for i in 0..n {
            (e1[i], e2[i]) = self.error_with(i, |j| Some(relative(j)), leader);
        }
    }

    /// Agent `i`'s consensus errors (e1_i, e2_i) of (22)–(23) from every agent's
    /// formation-relative state `relative[j]` = (x_j − δ_j, v_j − δ̇_j): the same sums as
    /// [`Self::errors`], for a caller that keeps one array of relative states and wants one
    /// agent at a time. O(degree of i).
    ///
    /// # Panics
    /// If `relative` has fewer entries than the graph has agents.
    pub fn error(
        &self,
        i: usize,
        relative: &[(Vec2, Vec2)],
        leader: (&Vec2, &Vec2),
    ) -> (Vec2, Vec2) {
        self.error_with(i, |j| Some(relative[j]), leader)
    }

    /// Agent `i`'s consensus errors of (22)–(23) with the formation-relative state of each
    /// agent j given by `relative(j)` — what agent i knows of it, for a channel that delays or
    /// drops states; `None` for a link that is down, whose term then drops out (a switching
    /// graph). [`Self::error`] is this with an array.
    ///
    /// # Panics
    /// If `relative(i)`, agent i's own state, is `None`.
    #[inline]
    pub fn error_with(
        &self,
        i: usize,
        mut relative: impl FnMut(usize) -> Option<(Vec2, Vec2)>,
        leader: (&Vec2, &Vec2),
    ) -> (Vec2, Vec2) {
        let own = relative(i).expect("agent i knows its own state");
        let range = self.row_start[i]..self.row_start[i + 1];
        let heard = self.cols[range].iter().map(|&j| relative(j));
        self.error_from(i, own, heard, leader)
    }

    /// The sums of (22)–(23) over agent i's links, in order, with `heard` what it knows of
    /// each neighbour.
    #[inline]
    fn error_from(
        &self,
        i: usize,
        (xi, vi): (Vec2, Vec2),
        heard: impl Iterator<Item = Option<(Vec2, Vec2)>>,
        (x_l, v_l): (&Vec2, &Vec2),
    ) -> (Vec2, Vec2) {
        // Formation-relative states x̄_i = x_i − δ_i: the common x_l cancels in differences.
        let mut a = Vec2::zeros();
        let mut b = Vec2::zeros();
        let range = self.row_start[i]..self.row_start[i + 1];
        for (heard, &w) in heard.zip(&self.weights[range]) {
            if let Some((xj, vj)) = heard {
                a += (xi - xj) * w;
                b += (vi - vj) * w;
            }
        }
        let bi = self.leader[i];
        (a + (xi - x_l) * bi, b + (vi - v_l) * bi)
    }
}

fn check_weight(i: usize, j: usize, value: f64) -> Result<(), GraphError> {
    if !value.is_finite() {
        return Err(GraphError::NonFinite { i, j, value });
    }
    if value < 0.0 {
        return Err(GraphError::Negative { i, j, value });
    }
    if i == j && value != 0.0 {
        return Err(GraphError::SelfLoop { i, value });
    }
    Ok(())
}

/// Eigenvalues of a symmetric matrix in nondecreasing order (faer's self-adjoint solver).
pub(crate) fn symmetric_eigenvalues(m: &DMatrix<f64>) -> Result<Vec<f64>, GraphError> {
    let view = faer::MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols());
    view.self_adjoint_eigenvalues(faer::Side::Lower)
        .map_err(|e| GraphError::Eigen(format!("{e:?}")))
}
