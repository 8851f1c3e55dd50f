//! The visual vocabulary (thesis §4.1): hierarchical k-means over 3D SIFT descriptors (a
//! vocabulary tree, Nister and Stewenius 2006). Each node's points are split by k-means
//! (k-means++ start) into `branching` children down to `depth` levels; the leaves are the words
//! (K = branching^depth, 10^3 = 1000 by default as the thesis). Subtrees are built in parallel,
//! each from its own seed derived from the vocabulary seed: same seed, same vocabulary.

use super::FeatureError;
use crate::learn::kmeans::{kmeans, nearest, KMeansParams};
use crate::learn::persist;
use crate::learn::rng::derive_seed;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Format version of saved vocabularies.
pub const VOCABULARY_VERSION: u32 = 1;

/// Vocabulary settings; defaults give the thesis's 1000 words.
#[derive(Debug, Clone, PartialEq)]
pub struct VocabularyParams {
    /// Children per node.
    pub branching: usize,
    /// Levels below the root.
    pub depth: usize,
    /// Lloyd iterations per node.
    pub max_iter: usize,
    /// k-means tolerance per node (scikit-learn's convention).
    pub tol: f64,
    /// k-means runs per node (best inertia kept).
    pub n_init: usize,
    /// Seed of the whole tree.
    pub seed: u64,
}

impl Default for VocabularyParams {
    fn default() -> Self {
        Self {
            branching: 10,
            depth: 3,
            max_iter: 100,
            tol: 1e-4,
            n_init: 1,
            seed: 0,
        }
    }
}

/// A node under construction.
struct Tree {
    center: Vec<f32>,
    children: Vec<Tree>,
}

/// A trained vocabulary tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Vocabulary {
    /// Descriptor dimension.
    pub dim: usize,
    /// Node centres, `nodes x dim` (node 0 is the root).
    centers: Vec<f32>,
    /// First child of each node (children are contiguous).
    first_child: Vec<u32>,
    /// Child count of each node (0 for a word).
    child_count: Vec<u32>,
    /// Word id of each node (`u32::MAX` for inner nodes).
    word_of: Vec<u32>,
    /// Node of each word.
    word_nodes: Vec<u32>,
}

impl Vocabulary {
    /// Builds the tree from the rows of `data` (`n x dim`).
    pub fn train(
        data: &[f32],
        dim: usize,
        params: &VocabularyParams,
    ) -> Result<Self, FeatureError> {
        if dim == 0 || !data.len().is_multiple_of(dim) || data.is_empty() {
            return Err(FeatureError::Invalid(format!(
                "vocabulary: {} values are not rows of {dim}",
                data.len()
            )));
        }
        if params.branching < 2 || params.depth == 0 {
            return Err(FeatureError::Invalid(format!(
                "vocabulary: branching {} (>= 2) and depth {} (>= 1)",
                params.branching, params.depth
            )));
        }
        if data.iter().any(|v| !v.is_finite()) {
            return Err(FeatureError::Invalid(
                "vocabulary: data holds NaN or infinity".into(),
            ));
        }
        let n = data.len() / dim;
        let mut mean = vec![0f64; dim];
        for r in data.chunks_exact(dim) {
            for (m, &v) in mean.iter_mut().zip(r) {
                *m += v as f64;
            }
        }
        let root = Tree {
            center: mean.iter().map(|m| (m / n as f64) as f32).collect(),
            children: split(data, dim, 1, params.seed, params)?,
        };
        Ok(Self::flatten(root, dim))
    }

    /// Lays the tree out breadth first, so each node's children are contiguous.
    fn flatten(root: Tree, dim: usize) -> Self {
        let mut v = Self {
            dim,
            centers: Vec::new(),
            first_child: Vec::new(),
            child_count: Vec::new(),
            word_of: Vec::new(),
            word_nodes: Vec::new(),
        };
        let mut queue = VecDeque::from([root]);
        let mut next_index = 1u32;
        while let Some(node) = queue.pop_front() {
            let id = v.child_count.len() as u32;
            v.centers.extend_from_slice(&node.center);
            v.first_child.push(next_index);
            v.child_count.push(node.children.len() as u32);
            if node.children.is_empty() {
                v.word_of.push(v.word_nodes.len() as u32);
                v.word_nodes.push(id);
            } else {
                v.word_of.push(u32::MAX);
            }
            next_index += node.children.len() as u32;
            queue.extend(node.children);
        }
        v
    }

    /// Number of words (leaves).
    pub fn len(&self) -> usize {
        self.word_nodes.len()
    }

    /// Whether there are no words.
    pub fn is_empty(&self) -> bool {
        self.word_nodes.is_empty()
    }

    /// The word of one descriptor: the nearest child at each level, down to a leaf.
    pub fn word(&self, x: &[f32]) -> u32 {
        let dim = self.dim;
        let mut node = 0usize;
        while self.child_count[node] > 0 {
            let first = self.first_child[node] as usize;
            let count = self.child_count[node] as usize;
            let (j, _) = nearest(x, &self.centers[first * dim..(first + count) * dim], dim);
            node = first + j;
        }
        self.word_of[node]
    }

    /// Words of the rows of `data` (`n x dim`), in parallel.
    pub fn words(&self, data: &[f32]) -> Result<Vec<u32>, FeatureError> {
        if !data.len().is_multiple_of(self.dim) {
            return Err(FeatureError::Invalid(format!(
                "vocabulary lookup: {} values are not rows of {}",
                data.len(),
                self.dim
            )));
        }
        Ok(data.par_chunks(self.dim).map(|x| self.word(x)).collect())
    }

    /// Word centres, `len() x dim`, in word order.
    pub fn word_centers(&self) -> Vec<f32> {
        let dim = self.dim;
        let mut out = Vec::with_capacity(self.len() * dim);
        for &n in &self.word_nodes {
            out.extend_from_slice(&self.centers[n as usize * dim..(n as usize + 1) * dim]);
        }
        out
    }

    /// Tree depth of each word (1 = child of the root).
    pub fn word_depths(&self) -> Vec<u32> {
        let mut depth = vec![0u32; self.child_count.len()];
        for n in 0..self.child_count.len() {
            let f = self.first_child[n] as usize;
            for c in f..f + self.child_count[n] as usize {
                depth[c] = depth[n] + 1;
            }
        }
        self.word_nodes.iter().map(|&n| depth[n as usize]).collect()
    }

    /// Sum of squared distances of the rows of `data` to their words' centres.
    pub fn inertia(&self, data: &[f32]) -> Result<f64, FeatureError> {
        let words = self.words(data)?;
        let dim = self.dim;
        Ok(data
            .par_chunks(dim)
            .zip(words.par_iter())
            .map(|(x, &w)| {
                let n = self.word_nodes[w as usize] as usize;
                crate::learn::kmeans::sq_dist(x, &self.centers[n * dim..(n + 1) * dim]) as f64
            })
            .sum())
    }
}

impl persist::Saved for Vocabulary {
    const KIND: &'static str = "vocabulary";
    const VERSION: u32 = VOCABULARY_VERSION;

    fn validate(&self) -> Result<(), String> {
        let nodes = self.child_count.len();
        let bad = |what: &str| Err(format!("vocabulary: {what} (a damaged or crafted file)"));
        if self.dim == 0
            || nodes == 0
            || self.centers.len() != nodes * self.dim
            || self.first_child.len() != nodes
            || self.word_of.len() != nodes
        {
            return bad("its node tables have different lengths");
        }
        for n in 0..nodes {
            let (first, count) = (self.first_child[n] as usize, self.child_count[n] as usize);
            if count > 0 && (first <= n || first + count > nodes) {
                return bad("a node's children are not after it in the tree");
            }
            let word = self.word_of[n];
            let is_word = (word as usize) < self.word_nodes.len()
                && self.word_nodes[word as usize] as usize == n;
            if (count == 0) != is_word {
                return bad("a leaf without its word, or a word that is not a leaf");
            }
        }
        Ok(())
    }
}

/// Children of a node holding `data`, at tree `level` (1 = below the root).
fn split(
    data: &[f32],
    dim: usize,
    level: usize,
    seed: u64,
    p: &VocabularyParams,
) -> Result<Vec<Tree>, FeatureError> {
    let n = data.len() / dim;
    if level > p.depth || n <= p.branching {
        return Ok(Vec::new());
    }
    let fit = kmeans(
        data,
        dim,
        &KMeansParams {
            k: p.branching,
            max_iter: p.max_iter,
            tol: p.tol,
            n_init: p.n_init,
            seed,
        },
    )?;
    let mut members: Vec<Vec<f32>> = vec![Vec::new(); p.branching];
    for (x, &l) in data.chunks_exact(dim).zip(&fit.labels) {
        members[l as usize].extend_from_slice(x);
    }
    members
        .into_par_iter()
        .enumerate()
        .map(|(j, sub)| {
            let children = if sub.is_empty() {
                Vec::new()
            } else {
                split(&sub, dim, level + 1, derive_seed(seed, j as u64 + 1), p)?
            };
            Ok(Tree {
                center: fit.centers[j * dim..(j + 1) * dim].to_vec(),
                children,
            })
        })
        .collect()
}
