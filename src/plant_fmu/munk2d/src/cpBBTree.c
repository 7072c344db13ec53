/* Copyright (c) 2025 Victor Blomqvist
 * Copyright (c) 2007-2024 Scott Lembcke and Howling Moon Software
 *
 * Permission is hereby granted, free of charge, to any person obtaining a copy
 * of this software and associated documentation files (the "Software"), to deal
 * in the Software without restriction, including without limitation the rights
 * to use, copy, modify, merge, publish, distribute, sublicense, and/or sell
 * copies of the Software, and to permit persons to whom the Software is
 * furnished to do so, subject to the following conditions:
 *
 * The above copyright notice and this permission notice shall be included in
 * all copies or substantial portions of the Software.
 *
 * THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND, EXPRESS OR
 * IMPLIED, INCLUDING BUT NOT LIMITED TO THE WARRANTIES OF MERCHANTABILITY,
 * FITNESS FOR A PARTICULAR PURPOSE AND NONINFRINGEMENT. IN NO EVENT SHALL THE
 * AUTHORS OR COPYRIGHT HOLDERS BE LIABLE FOR ANY CLAIM, DAMAGES OR OTHER
 * LIABILITY, WHETHER IN AN ACTION OF CONTRACT, TORT OR OTHERWISE, ARISING FROM,
 * OUT OF OR IN CONNECTION WITH THE SOFTWARE OR THE USE OR OTHER DEALINGS IN THE
 * SOFTWARE.
 */

#include "stdlib.h"
#include "stdio.h"
#include <limits.h>

#include "chipmunk/chipmunk_private.h"

// Use the default 64-bit leaf's timestamp padding without growing Node.
// Preserve the existing layout and removal path for other configurations.
#if UINTPTR_MAX == UINT64_MAX && UINT_MAX == UINT32_MAX && !defined(CP_TIMESTAMP_TYPE)
#define CP_BBTREE_LEAF_INDEX
#endif

static inline cpSpatialIndexClass *Klass(void);

// Growable node stack for iterative tree traversal.
// Starts with a stack-allocated array of CP_BBTREE_STACK_INIT_SIZE entries.
// If more space is needed, switches to a heap-allocated buffer that doubles in size.
// This handles arbitrarily deep (degenerate/unbalanced) trees without stack overflow.
#define CP_BBTREE_STACK_INIT_SIZE 64

#include "string.h"

#define CP_STACK_INIT(name) \
	Node *name##_local[CP_BBTREE_STACK_INIT_SIZE]; \
	Node **name = name##_local; \
	int name##_top = 0; \
	int name##_cap = CP_BBTREE_STACK_INIT_SIZE;

#define CP_STACK_PUSH(name, val) do { \
	if(name##_top >= name##_cap){ \
		int new_cap = name##_cap * 2; \
		if(name == name##_local){ \
			name = (Node **)cpcalloc(new_cap, sizeof(Node *)); \
			memcpy(name, name##_local, name##_cap * sizeof(Node *)); \
		} else { \
			name = (Node **)cprealloc(name, new_cap * sizeof(Node *)); \
		} \
		name##_cap = new_cap; \
	} \
	name[name##_top++] = (val); \
} while(0)

#define CP_STACK_POP(name) (name[--name##_top])

#define CP_STACK_NOTEMPTY(name) (name##_top > 0)

#define CP_STACK_FREE(name) do { \
	if(name != name##_local) cpfree(name); \
} while(0)


typedef struct Node Node;
typedef struct Pair Pair;

struct cpBBTree {
	cpSpatialIndex spatialIndex;
	cpBBTreeVelocityFunc velocityFunc;

	cpHashSet *leaves;
	cpArray *leafArray;
	Node *root;

	Node *pooledNodes;
	Pair *pooledPairs;
	cpArray *allocatedBuffers;

	cpTimestamp stamp;
	cpBBTreeOwnerFunc ownerKey, queryKey;
	cpBool cacheOwnerQueries;
	cpBool ownersActive;
};

struct Node {
	void *obj;
	cpBB bb;
	Node *parent;

	union {
		// Internal nodes
		struct
		{
			Node *a, *b;
			const void *owner;
		} children;

		// Leaves
		struct {
			cpTimestamp stamp;
#ifdef CP_BBTREE_LEAF_INDEX
			int arrayIndex;
#endif
			Pair *pairs;
			Pair *ownedPairs;
		} leaf;
	} node;
};

// Can't use anonymous unions and still get good x-compiler compatability
#define A node.children.a
#define B node.children.b
#define STAMP node.leaf.stamp
#define PAIRS node.leaf.pairs
#define OWNED_PAIRS node.leaf.ownedPairs
#define LEAF_HAS_PAIRS(leaf) ((leaf)->PAIRS || (leaf)->OWNED_PAIRS)
#ifdef CP_BBTREE_LEAF_INDEX
#define ARRAY_INDEX node.leaf.arrayIndex
#endif

typedef struct Thread {
	Pair *prev;
	Node *leaf;
	Pair *next;
} Thread;

struct Pair {
	Thread a, b;
	cpCollisionID id;
};

//MARK: Misc Functions

static inline cpBB
GetBBForBounds(cpBBTree *tree, void *obj, cpBB bb)
{
	cpBBTreeVelocityFunc velocityFunc = tree->velocityFunc;
	if(velocityFunc){
		cpFloat coef = 0.1f;
		cpFloat x = (bb.r - bb.l)*coef;
		cpFloat y = (bb.t - bb.b)*coef;

		cpVect v = cpvmult(velocityFunc(obj), 0.1f);
		return cpBBNew(bb.l + cpfmin(-x, v.x), bb.b + cpfmin(-y, v.y), bb.r + cpfmax(x, v.x), bb.t + cpfmax(y, v.y));
	} else {
		return bb;
	}
}

static inline cpBB
GetBB(cpBBTree *tree, void *obj)
{
	return GetBBForBounds(tree, obj, tree->spatialIndex.bbfunc(obj));
}

static inline cpBBTree *
GetTree(cpSpatialIndex *index)
{
	return (index && index->klass == Klass() ? (cpBBTree *)index : NULL);
}

static inline Node *
GetRootIfTree(cpSpatialIndex *index){
	return (index && index->klass == Klass() ? ((cpBBTree *)index)->root : NULL);
}

static inline cpBBTree *
GetMasterTree(cpBBTree *tree)
{
	cpBBTree *dynamicTree = GetTree(tree->spatialIndex.dynamicIndex);
	return (dynamicTree ? dynamicTree : tree);
}

static inline void
IncrementStamp(cpBBTree *tree)
{
	cpBBTree *dynamicTree = GetTree(tree->spatialIndex.dynamicIndex);
	if(dynamicTree){
		dynamicTree->stamp++;
	} else {
		tree->stamp++;
	}
}

//MARK: Pair/Thread Functions

static void
PairRecycle(cpBBTree *tree, Pair *pair)
{
	// Share the pool of the master tree.
	// TODO: would be lovely to move the pairs stuff into an external data structure.
	tree = GetMasterTree(tree);

	pair->a.next = tree->pooledPairs;
	tree->pooledPairs = pair;
}

static Pair *
PairFromPool(cpBBTree *tree)
{
	// Share the pool of the master tree.
	// TODO: would be lovely to move the pairs stuff into an external data structure.
	tree = GetMasterTree(tree);

	Pair *pair = tree->pooledPairs;

	if(pair){
		tree->pooledPairs = pair->a.next;
		return pair;
	} else {
		// Pool is exhausted, make more
		int count = CP_BUFFER_BYTES/sizeof(Pair);
		cpAssertHard(count, "Internal Error: Buffer size is too small.");

		Pair *buffer = (Pair *)cpcalloc(1, CP_BUFFER_BYTES);
		cpArrayPush(tree->allocatedBuffers, buffer);

		// push all but the first one, return the first instead
		for(int i=1; i<count; i++) PairRecycle(tree, buffer + i);
		return buffer;
	}
}

/* Separate endpoint-role lists reuse the existing pair threads. Insertion at
 * each role's head preserves the old combined list's filtered callback order.
 * Pair storage is unchanged; a leaf gains one additional private head pointer. */
static inline void ThreadUnlinkA(Thread thread)
{
 if(thread.next) thread.next->a.prev=thread.prev;
 if(thread.prev) thread.prev->a.next=thread.next;
 else thread.leaf->PAIRS=thread.next;
}
static inline void ThreadUnlinkB(Thread thread)
{
 if(thread.next) thread.next->b.prev=thread.prev;
 if(thread.prev) thread.prev->b.next=thread.next;
 else thread.leaf->OWNED_PAIRS=thread.next;
}
static void PairsClear(Node *leaf,cpBBTree *tree)
{
 Pair *pair=leaf->PAIRS;
 leaf->PAIRS=NULL;
 while(pair){
  Pair *next=pair->a.next;
  ThreadUnlinkB(pair->b);
  PairRecycle(tree,pair);
  pair=next;
 }
 pair=leaf->OWNED_PAIRS;
 leaf->OWNED_PAIRS=NULL;
 while(pair){
  Pair *next=pair->b.next;
  ThreadUnlinkA(pair->a);
  PairRecycle(tree,pair);
  pair=next;
 }
}
static void PairInsert(Node *a,Node *b,cpBBTree *tree)
{
 Pair *nextA=a->PAIRS,*nextB=b->OWNED_PAIRS;
 Pair *pair=PairFromPool(tree);
 Pair temp={{NULL,a,nextA},{NULL,b,nextB},0};
 a->PAIRS=b->OWNED_PAIRS=pair;
 *pair=temp;
 if(nextA) nextA->a.prev=pair;
 if(nextB) nextB->b.prev=pair;
}

//MARK: Node Functions

static void
NodeRecycle(cpBBTree *tree, Node *node)
{
	node->parent = tree->pooledNodes;
	tree->pooledNodes = node;
}

static Node *
NodeFromPool(cpBBTree *tree)
{
	Node *node = tree->pooledNodes;

	if(node){
		tree->pooledNodes = node->parent;
		return node;
	} else {
		// Pool is exhausted, make more
		int count = CP_BUFFER_BYTES/sizeof(Node);
		cpAssertHard(count, "Internal Error: Buffer size is too small.");

		Node *buffer = (Node *)cpcalloc(1, CP_BUFFER_BYTES);
		cpArrayPush(tree->allocatedBuffers, buffer);

		// push all but the first one, return the first instead
		for(int i=1; i<count; i++) NodeRecycle(tree, buffer + i);
		return buffer;
	}
}

static inline void
NodeSetA(Node *node, Node *value)
{
	node->A = value;
	value->parent = node;
}

static inline void
NodeSetB(Node *node, Node *value)
{
	node->B = value;
	value->parent = node;
}

static inline const void *NodeOwner(cpBBTree *tree, Node *node)
{
	if(!tree->ownerKey) return NULL;
	return node->obj ? tree->ownerKey(node->obj) : node->node.children.owner;
}
static inline void UpdateOwner(cpBBTree *tree, Node *node)
{
	const void *a = NodeOwner(tree, node->A), *b = NodeOwner(tree, node->B);
	node->node.children.owner = (a && a == b) ? a : NULL;
}
static inline void PropagateOwner(cpBBTree *tree, Node *node)
{
	if(!tree->ownersActive) return;
	/* Bounds are maintained independently. Snapshot each cached owner BEFORE
	 * writing it: replacing a child must not hide a change from its ancestors. */
	for(; node; node = node->parent)
	{
		const void *previous = node->node.children.owner;
		UpdateOwner(tree, node);
		if(previous == node->node.children.owner) break;
	}
}

static Node *
NodeNew(cpBBTree *tree, Node *a, Node *b)
{
	Node *node = NodeFromPool(tree);

	node->obj = NULL;
	node->bb = cpBBMerge(a->bb, b->bb);
	node->parent = NULL;

	NodeSetA(node, a);
	NodeSetB(node, b);
	if(tree->ownersActive)
		UpdateOwner(tree, node);
	else
		node->node.children.owner = NULL;

	return node;
}

static inline cpBool
NodeIsLeaf(Node *node)
{
	return (node->obj != NULL);
}

static inline Node *
NodeOther(Node *node, Node *child)
{
	return (node->A == child ? node->B : node->A);
}

static inline void
NodeReplaceChild(Node *parent, Node *child, Node *value, cpBBTree *tree)
{
	cpAssertSoft(!NodeIsLeaf(parent), "Internal Error: Cannot replace child of a leaf.");
	cpAssertSoft(child == parent->A || child == parent->B, "Internal Error: Node is not a child of parent.");

	if(parent->A == child){
		NodeRecycle(tree, parent->A);
		NodeSetA(parent, value);
	} else {
		NodeRecycle(tree, parent->B);
		NodeSetB(parent, value);
	}

	for(Node *node=parent; node; node = node->parent){
		node->bb = cpBBMerge(node->A->bb, node->B->bb);
	}
	PropagateOwner(tree, parent);
}

//MARK: Subtree Functions

static inline cpFloat
cpBBProximity(cpBB a, cpBB b)
{
	return cpfabs(a.l + a.r - b.l - b.r) + cpfabs(a.b + a.t - b.b - b.t);
}

static Node *
SubtreeInsert(Node *subtree, Node *leaf, cpBBTree *tree)
{
	if(subtree == NULL){
		return leaf;
	} else if(NodeIsLeaf(subtree)){
		return NodeNew(tree, leaf, subtree);
	} else {
		// Walk down the tree iteratively to find the leaf to pair with.
		Node *node = subtree;
		while(!NodeIsLeaf(node)){
			cpBB a = node->A->bb;
			cpBB b = node->B->bb;
			cpBB leafBB = leaf->bb;
			cpFloat cost_a = (b.r - b.l)*(b.t - b.b) +
				(cpfmax(a.r, leafBB.r) - cpfmin(a.l, leafBB.l))*(cpfmax(a.t, leafBB.t) - cpfmin(a.b, leafBB.b));
			cpFloat cost_b = (a.r - a.l)*(a.t - a.b) +
				(cpfmax(b.r, leafBB.r) - cpfmin(b.l, leafBB.l))*(cpfmax(b.t, leafBB.t) - cpfmin(b.b, leafBB.b));

			if(cost_a == cost_b){
				cost_a = cpBBProximity(node->A->bb, leaf->bb);
				cost_b = cpBBProximity(node->B->bb, leaf->bb);
			}

			if(cost_b < cost_a){
				node = node->B;
			} else {
				node = node->A;
			}
		}

		// node is now a leaf. Create a new internal node joining it with the new leaf.
		Node *parent = node->parent;
		Node *newNode = NodeNew(tree, leaf, node);

		// Attach the new node to the parent in place of the old leaf.
		if(parent->A == node){
			NodeSetA(parent, newNode);
		} else {
			NodeSetB(parent, newNode);
		}

		// Walk back up using parent pointers and update bounding boxes.
		for(Node *n = parent; n; n = n->parent){
			n->bb = cpBBMerge(n->bb, leaf->bb);
		}
		PropagateOwner(tree, parent);

		return subtree;
	}
}

static void
SubtreeQuery(Node *subtree, void *obj, cpBB bb, cpSpatialIndexQueryFunc func, void *data)
{
	CP_STACK_INIT(stack);

	CP_STACK_PUSH(stack, subtree);

	while(CP_STACK_NOTEMPTY(stack)){
		Node *node = CP_STACK_POP(stack);
		if(cpBBIntersects(node->bb, bb)){
			if(NodeIsLeaf(node)){
				func(obj, node->obj, 0, data);
			} else {
				// Push B first, then A, so that A is processed first (LIFO order)
				// to maintain the same traversal order as the original recursive version.
				CP_STACK_PUSH(stack, node->B);
				CP_STACK_PUSH(stack, node->A);
			}
		}
	}

	CP_STACK_FREE(stack);
}


static cpFloat
SubtreeSegmentQuery(Node *subtree, void *obj, cpVect a, cpVect b, cpFloat radius, cpFloat t_exit, cpSpatialIndexSegmentQueryFunc func, void *data)
{
	CP_STACK_INIT(stack);

	CP_STACK_PUSH(stack, subtree);

	while(CP_STACK_NOTEMPTY(stack)){
		Node *node = CP_STACK_POP(stack);
		if(NodeIsLeaf(node)){
			t_exit = cpfmin(t_exit, func(obj, node->obj, data));
		} else {
			cpBB bb_a = node->A->bb, bb_b = node->B->bb;
			if(radius > 0.0f){
				bb_a = cpBBNew(bb_a.l - radius, bb_a.b - radius, bb_a.r + radius, bb_a.t + radius);
				bb_b = cpBBNew(bb_b.l - radius, bb_b.b - radius, bb_b.r + radius, bb_b.t + radius);
			}
			cpFloat t_a = cpBBSegmentQuery(bb_a, a, b);
			cpFloat t_b = cpBBSegmentQuery(bb_b, a, b);

			// Push the farther child first so the nearer child is processed first (LIFO).
			// This maximizes early pruning via t_exit.
			if(t_a < t_b){
				if(t_b < t_exit) CP_STACK_PUSH(stack, node->B);
				if(t_a < t_exit) CP_STACK_PUSH(stack, node->A);
			} else {
				if(t_a < t_exit) CP_STACK_PUSH(stack, node->A);
				if(t_b < t_exit) CP_STACK_PUSH(stack, node->B);
			}
		}
	}

	CP_STACK_FREE(stack);
	return t_exit;
}

static void
SubtreeRecycle(cpBBTree *tree, Node *node)
{
	CP_STACK_INIT(stack);

	CP_STACK_PUSH(stack, node);

	while(CP_STACK_NOTEMPTY(stack)){
		Node *current = CP_STACK_POP(stack);
		if(!NodeIsLeaf(current)){
			CP_STACK_PUSH(stack, current->B);
			CP_STACK_PUSH(stack, current->A);
			NodeRecycle(tree, current);
		}
	}

	CP_STACK_FREE(stack);
}

static inline Node *
SubtreeRemove(Node *subtree, Node *leaf, cpBBTree *tree)
{
	if(leaf == subtree){
		return NULL;
	} else {
		Node *parent = leaf->parent;
		if(parent == subtree){
			Node *other = NodeOther(subtree, leaf);
			other->parent = subtree->parent;
			NodeRecycle(tree, subtree);
			return other;
		} else {
			NodeReplaceChild(parent->parent, parent, NodeOther(parent, leaf), tree);
			return subtree;
		}
	}
}

// Keep one-time bootstrap code out of the hot owner-query function. This is
// only a code-placement hint: activation still runs before any owner read.
#if defined(__GNUC__) || defined(__clang__)
#define CP_OWNER_BOOTSTRAP_COLD __attribute__((cold, noinline))
#elif defined(_MSC_VER)
#define CP_OWNER_BOOTSTRAP_COLD __declspec(noinline)
#else
#define CP_OWNER_BOOTSTRAP_COLD
#endif

static CP_OWNER_BOOTSTRAP_COLD void RebuildOwners(cpBBTree *tree)
{
	// Iterative postorder using existing parent links: no recursion or allocation.
	Node *root = tree->root;
	if(!root) return;
	Node *node = root;
	while(!node->obj)
		node = node->A;
	for(;;)
	{
		if(node == root) break;
		Node *parent = node->parent;
		if(node == parent->A)
		{
			node = parent->B;
			while(!node->obj)
				node = node->A;
		}
		else
		{
			UpdateOwner(tree, parent);
			node = parent;
		}
	}
}

static CP_OWNER_BOOTSTRAP_COLD void ActivateOwners(cpBBTree *tree)
{
	cpBBTree *master = GetMasterTree(tree);
	cpBBTree *other = GetTree(master->spatialIndex.staticIndex);
	if(!master->ownersActive) RebuildOwners(master);
	if(other && !other->ownersActive) RebuildOwners(other);
	// Publish validity only after BOTH linked roots have been rebuilt. Owner-key
	// callbacks are pure; user collision callbacks are never called by rebuild.
	master->ownersActive = cpTrue;
	if(other) other->ownersActive = cpTrue;
}
#undef CP_OWNER_BOOTSTRAP_COLD

//MARK: Marking Functions

typedef struct MarkContext {
	cpBBTree *tree;
	Node *staticRoot;
	cpSpatialIndexQueryFunc func;
	void *data;
} MarkContext;

static void MarkLeafQueryPlain(Node *subtree, Node *leaf, cpBool left, MarkContext *context)
{
	CP_STACK_INIT(stack);

	CP_STACK_PUSH(stack, subtree);

	while(CP_STACK_NOTEMPTY(stack))
	{
		Node *node = CP_STACK_POP(stack);
		if(cpBBIntersects(leaf->bb, node->bb))
		{
			if(NodeIsLeaf(node))
			{
				if(left)
				{
					PairInsert(leaf, node, context->tree);
				}
				else
				{
					if(node->STAMP < leaf->STAMP) PairInsert(node, leaf, context->tree);
					context->func(leaf->obj, node->obj, 0, context->data);
				}
			}
			else
			{
				CP_STACK_PUSH(stack, node->B);
				CP_STACK_PUSH(stack, node->A);
			}
		}
	}

	CP_STACK_FREE(stack);
}

static void MarkLeafQueryOwned(Node *subtree, Node *leaf, cpBool left, MarkContext *context,
							   const void *owner)
{
	cpBBTree *tree = context->tree;
	if(!tree->ownersActive) ActivateOwners(tree);
	CP_STACK_INIT(stack);

	CP_STACK_PUSH(stack, subtree);

	while(CP_STACK_NOTEMPTY(stack))
	{
		Node *node = CP_STACK_POP(stack);
		if(!NodeIsLeaf(node) && node->node.children.owner == owner) continue;
		if(cpBBIntersects(leaf->bb, node->bb))
		{
			if(NodeIsLeaf(node))
			{
				if(NodeOwner(tree, node) == owner) continue;
				if(left)
				{
					PairInsert(leaf, node, context->tree);
				}
				else
				{
					if(node->STAMP < leaf->STAMP) PairInsert(node, leaf, context->tree);
					context->func(leaf->obj, node->obj, 0, context->data);
				}
			}
			else
			{
				CP_STACK_PUSH(stack, node->B);
				CP_STACK_PUSH(stack, node->A);
			}
		}
	}

	CP_STACK_FREE(stack);
}

static inline const void *QueryOwner(cpBBTree *tree, Node *leaf)
{
	return tree->queryKey ? tree->queryKey(leaf->obj)
						  : (tree->ownerKey ? tree->ownerKey(leaf->obj) : NULL);
}
static void MarkLeafQuery(Node *subtree, Node *leaf, cpBool left, MarkContext *context)
{
	const void *owner = QueryOwner(context->tree, leaf);
	if(owner)
		MarkLeafQueryOwned(subtree, leaf, left, context, owner);
	else
		MarkLeafQueryPlain(subtree, leaf, left, context);
}
static void MarkLeafQueriesCached(Node *leaf, MarkContext *context, const void *owner)
{
	Node *staticRoot = context->staticRoot;
	// Dispatch once per leaf. Neither loop below re-evaluates eligibility.
	if(owner)
	{
		if(staticRoot) MarkLeafQueryOwned(staticRoot, leaf, cpFalse, context, owner);
		for(Node *node = leaf; node->parent; node = node->parent)
		{
			if(node == node->parent->A)
				MarkLeafQueryOwned(node->parent->B, leaf, cpTrue, context, owner);
			else
				MarkLeafQueryOwned(node->parent->A, leaf, cpFalse, context, owner);
		}
	}
	else
	{
		if(staticRoot) MarkLeafQueryPlain(staticRoot, leaf, cpFalse, context);
		for(Node *node = leaf; node->parent; node = node->parent)
		{
			if(node == node->parent->A)
				MarkLeafQueryPlain(node->parent->B, leaf, cpTrue, context);
			else
				MarkLeafQueryPlain(node->parent->A, leaf, cpFalse, context);
		}
	}
}

static void
MarkLeaf(Node *leaf, MarkContext *context)
{
	cpBBTree *tree = context->tree;
	if(leaf->STAMP == GetMasterTree(tree)->stamp){
		if(tree->cacheOwnerQueries || !tree->queryKey)
		{
			MarkLeafQueriesCached(leaf, context, QueryOwner(tree, leaf));
			return;
		}
		Node *staticRoot = context->staticRoot;
		if(staticRoot) MarkLeafQuery(staticRoot, leaf, cpFalse, context);

		for(Node *node = leaf; node->parent; node = node->parent){
			if(node == node->parent->A){
				MarkLeafQuery(node->parent->B, leaf, cpTrue, context);
			} else {
				MarkLeafQuery(node->parent->A, leaf, cpFalse, context);
			}
		}
	} else {
  for(Pair *pair=leaf->OWNED_PAIRS;pair;pair=pair->b.next)
   pair->id=context->func(pair->a.leaf->obj,leaf->obj,pair->id,context->data);
	}
}

static void
MarkSubtree(Node *subtree, MarkContext *context)
{
	CP_STACK_INIT(stack);

	CP_STACK_PUSH(stack, subtree);

	while(CP_STACK_NOTEMPTY(stack)){
		Node *node = CP_STACK_POP(stack);
		if(NodeIsLeaf(node)){
			MarkLeaf(node, context);
		} else {
			CP_STACK_PUSH(stack, node->B);
			CP_STACK_PUSH(stack, node->A);
		}
	}

	CP_STACK_FREE(stack);
}

//MARK: Leaf Functions

static Node *
LeafNew(cpBBTree *tree, void *obj, cpBB bb)
{
	Node *node = NodeFromPool(tree);
	node->obj = obj;
	node->bb = GetBB(tree, obj);

	node->parent = NULL;
	node->STAMP = 0;
	node->PAIRS = NULL;
	node->OWNED_PAIRS = NULL;

	return node;
}

static cpBool
LeafUpdate(Node *leaf, cpBBTree *tree)
{
	Node *root = tree->root;
	cpBB bb = tree->spatialIndex.bbfunc(leaf->obj);

	if(!cpBBContainsBB(leaf->bb, bb)){
		Node *staticRoot = GetRootIfTree(tree->spatialIndex.staticIndex);
		if(!LEAF_HAS_PAIRS(leaf) && tree->velocityFunc && staticRoot == NULL){
			cpVect velocity = tree->velocityFunc(leaf->obj);
			cpFloat width = bb.r - bb.l;
			cpFloat height = bb.t - bb.b;
			if(cpvlengthsq(velocity) >= 64.0f*64.0f && width >= 0.5f && height >= 0.5f){
				cpFloat coef = 0.3f;
				cpFloat x = width*coef;
				cpFloat y = height*coef;
				cpVect v = cpvmult(velocity, coef);
				leaf->bb = cpBBNew(bb.l + cpfmin(-x, v.x), bb.b + cpfmin(-y, v.y), bb.r + cpfmax(x, v.x), bb.t + cpfmax(y, v.y));
			} else {
				leaf->bb = GetBBForBounds(tree, leaf->obj, bb);
			}
		} else {
			leaf->bb = GetBBForBounds(tree, leaf->obj, bb);
		}

		root = SubtreeRemove(root, leaf, tree);
		tree->root = SubtreeInsert(root, leaf, tree);

		PairsClear(leaf, tree);
		leaf->STAMP = GetMasterTree(tree)->stamp;

		return cpTrue;
	} else {
		return cpFalse;
	}
}

static cpCollisionID VoidQueryFunc(void *obj1, void *obj2, cpCollisionID id, void *data){return id;}

static void
LeafAddPairs(Node *leaf, cpBBTree *tree)
{
	cpSpatialIndex *dynamicIndex = tree->spatialIndex.dynamicIndex;
	if(dynamicIndex){
		Node *dynamicRoot = GetRootIfTree(dynamicIndex);
		if(dynamicRoot){
			cpBBTree *dynamicTree = GetTree(dynamicIndex);
			MarkContext context = {dynamicTree, NULL, NULL, NULL};
			MarkLeafQuery(dynamicRoot, leaf, cpTrue, &context);
		}
	} else {
		Node *staticRoot = GetRootIfTree(tree->spatialIndex.staticIndex);
		MarkContext context = {tree, staticRoot, VoidQueryFunc, NULL};
		MarkLeaf(leaf, &context);
	}
}

//MARK: Memory Management Functions

cpBBTree *
cpBBTreeAlloc(void)
{
	return (cpBBTree *)cpcalloc(1, sizeof(cpBBTree));
}

static cpBool
leafSetEql(void *obj, Node *node)
{
	return (obj == node->obj);
}

static void *
leafSetTrans(void *obj, cpBBTree *tree)
{
	return LeafNew(tree, obj, tree->spatialIndex.bbfunc(obj));
}

cpSpatialIndex *
cpBBTreeInit(cpBBTree *tree, cpSpatialIndexBBFunc bbfunc, cpSpatialIndex *staticIndex)
{
	cpSpatialIndexInit((cpSpatialIndex *)tree, Klass(), bbfunc, staticIndex);

	tree->velocityFunc = NULL;
	tree->ownerKey = NULL;
	tree->queryKey = NULL;
	tree->cacheOwnerQueries = cpFalse;
	tree->ownersActive = cpTrue;

	tree->leaves = cpHashSetNew(0, (cpHashSetEqlFunc)leafSetEql);
	tree->leafArray = cpArrayNew(0);
	tree->root = NULL;

	tree->pooledNodes = NULL;
	tree->allocatedBuffers = cpArrayNew(0);

	tree->stamp = 0;

	return (cpSpatialIndex *)tree;
}

cpBool cpBBTreeConfigureOwners(cpSpatialIndex *index, cpBBTreeOwnerFunc ownerKey,
							   cpBBTreeOwnerFunc queryKey)
{
	cpBBTree *tree = GetTree(index);
	if(!tree) return cpFalse;
	tree = GetMasterTree(tree);
	cpBBTree *other = GetTree(tree->spatialIndex.staticIndex);
	cpAssertHard(!tree->root && (!other || !other->root),
				 "Configure owner keys before inserting objects.");
	cpAssertHard(ownerKey || !queryKey, "Query owner key requires a stable owner key.");
	tree->ownerKey = ownerKey;
	tree->queryKey = queryKey;
	if(other)
	{
		other->ownerKey = ownerKey;
		other->queryKey = queryKey;
	}
	tree->ownersActive = cpTrue;
	if(other) other->ownersActive = cpTrue;
	tree->cacheOwnerQueries = cpFalse;
	if(other) other->cacheOwnerQueries = cpFalse;
	return cpTrue;
}
cpBool cpBBTreeCacheOwnerQueries(cpSpatialIndex *index, cpBool stable)
{
	cpBBTree *tree = GetTree(index);
	if(!tree) return cpFalse;
	tree = GetMasterTree(tree);
	cpBBTree *other = GetTree(tree->spatialIndex.staticIndex);
	if(tree->root || (other && other->root)) return cpFalse;
	tree->cacheOwnerQueries = stable;
	if(other) other->cacheOwnerQueries = stable;
	return cpTrue;
}
cpBool cpBBTreeDeferOwners(cpSpatialIndex *index)
{
	cpBBTree *tree = GetTree(index);
	if(!tree) return cpFalse;
	tree = GetMasterTree(tree);
	cpBBTree *other = GetTree(tree->spatialIndex.staticIndex);
	if(!tree->ownerKey || tree->root || (other && other->root)) return cpFalse;
	tree->ownersActive = cpFalse;
	if(other) other->ownersActive = cpFalse;
	return cpTrue;
}
cpBool cpBBTreeOwnersConfigured(cpSpatialIndex *index)
{
	cpBBTree *tree = GetTree(index);
	return tree && tree->ownerKey;
}

void
cpBBTreeSetVelocityFunc(cpSpatialIndex *index, cpBBTreeVelocityFunc func)
{
	if(index->klass != Klass()){
		cpAssertWarn(cpFalse, "Ignoring cpBBTreeSetVelocityFunc() call to non-tree spatial index.");
		return;
	}

	((cpBBTree *)index)->velocityFunc = func;
}

cpSpatialIndex *
cpBBTreeNew(cpSpatialIndexBBFunc bbfunc, cpSpatialIndex *staticIndex)
{
	return cpBBTreeInit(cpBBTreeAlloc(), bbfunc, staticIndex);
}

static void
cpBBTreeDestroy(cpBBTree *tree)
{
	cpHashSetFree(tree->leaves);
	cpArrayFree(tree->leafArray);

	if(tree->allocatedBuffers) cpArrayFreeEach(tree->allocatedBuffers, cpfree);
	cpArrayFree(tree->allocatedBuffers);
}

//MARK: Insert/Remove

static void
cpBBTreeInsert(cpBBTree *tree, void *obj, cpHashValue hashid)
{
	Node *leaf = (Node *)cpHashSetInsert(tree->leaves, hashid, obj, (cpHashSetTransFunc)leafSetTrans, tree);
#ifdef CP_BBTREE_LEAF_INDEX
	leaf->ARRAY_INDEX = tree->leafArray->num;
#endif
	cpArrayPush(tree->leafArray, leaf);

	Node *root = tree->root;
	tree->root = SubtreeInsert(root, leaf, tree);

	leaf->STAMP = GetMasterTree(tree)->stamp;
	LeafAddPairs(leaf, tree);
	IncrementStamp(tree);
}

static void
cpBBTreeRemove(cpBBTree *tree, void *obj, cpHashValue hashid)
{
	Node *leaf = (Node *)cpHashSetRemove(tree->leaves, hashid, obj);
#ifdef CP_BBTREE_LEAF_INDEX
	cpArray *array = tree->leafArray;
	int index = leaf->ARRAY_INDEX;
	Node *last = (Node *)array->arr[--array->num];
	array->arr[index] = last;
	last->ARRAY_INDEX = index;
	array->arr[array->num] = NULL;
#else
	cpArrayDeleteObj(tree->leafArray, leaf);
#endif

	tree->root = SubtreeRemove(tree->root, leaf, tree);
	PairsClear(leaf, tree);
	NodeRecycle(tree, leaf);
}

static cpBool
cpBBTreeContains(cpBBTree *tree, void *obj, cpHashValue hashid)
{
	return (cpHashSetFind(tree->leaves, hashid, obj) != NULL);
}

//MARK: Reindex

static void
cpBBTreeReindexQuery(cpBBTree *tree, cpSpatialIndexQueryFunc func, void *data)
{
	if(!tree->root) return;

	// LeafUpdate() may modify tree->root. Iterate the dense leaf array for locality.
	for(int i=0; i<tree->leafArray->num; i++){
		LeafUpdate((Node *)tree->leafArray->arr[i], tree);
	}

	cpSpatialIndex *staticIndex = tree->spatialIndex.staticIndex;
	Node *staticRoot = (staticIndex && staticIndex->klass == Klass() ? ((cpBBTree *)staticIndex)->root : NULL);

	MarkContext context = {tree, staticRoot, func, data};
	MarkSubtree(tree->root, &context);
	if(staticIndex && !staticRoot) cpSpatialIndexCollideStatic((cpSpatialIndex *)tree, staticIndex, func, data);

	IncrementStamp(tree);
}

static void
cpBBTreeReindex(cpBBTree *tree)
{
	cpBBTreeReindexQuery(tree, VoidQueryFunc, NULL);
}

static void
cpBBTreeReindexObject(cpBBTree *tree, void *obj, cpHashValue hashid)
{
	Node *leaf = (Node *)cpHashSetFind(tree->leaves, hashid, obj);
	if(leaf){
		if(LeafUpdate(leaf, tree)) LeafAddPairs(leaf, tree);
		IncrementStamp(tree);
	}
}

//MARK: Query

static void
cpBBTreeSegmentQuery(cpBBTree *tree, void *obj, cpVect a, cpVect b, cpFloat t_exit, cpSpatialIndexSegmentQueryFunc func, void *data)
{
	Node *root = tree->root;
	if(root) SubtreeSegmentQuery(root, obj, a, b, 0.0f, t_exit, func, data);
}

cpBool
cpBBTreeSegmentQueryRadius(cpSpatialIndex *index, void *obj, cpVect a, cpVect b, cpFloat radius, cpFloat t_exit, cpSpatialIndexSegmentQueryFunc func, void *data)
{
	cpBBTree *tree = GetTree(index);
	if(!tree) return cpFalse;
	if(tree->root) SubtreeSegmentQuery(tree->root, obj, a, b, radius, t_exit, func, data);
	return cpTrue;
}

static void
cpBBTreeQuery(cpBBTree *tree, void *obj, cpBB bb, cpSpatialIndexQueryFunc func, void *data)
{
	if(tree->root) SubtreeQuery(tree->root, obj, bb, func, data);
}

//MARK: Misc

static int
cpBBTreeCount(cpBBTree *tree)
{
	return cpHashSetCount(tree->leaves);
}

static void
cpBBTreeEach(cpBBTree *tree, cpSpatialIndexIteratorFunc func, void *data)
{
	for(int i=0; i<tree->leafArray->num; i++){
		Node *leaf = (Node *)tree->leafArray->arr[i];
		func(leaf->obj, data);
	}
}

static cpSpatialIndexClass klass = {
	(cpSpatialIndexDestroyImpl)cpBBTreeDestroy,

	(cpSpatialIndexCountImpl)cpBBTreeCount,
	(cpSpatialIndexEachImpl)cpBBTreeEach,

	(cpSpatialIndexContainsImpl)cpBBTreeContains,
	(cpSpatialIndexInsertImpl)cpBBTreeInsert,
	(cpSpatialIndexRemoveImpl)cpBBTreeRemove,

	(cpSpatialIndexReindexImpl)cpBBTreeReindex,
	(cpSpatialIndexReindexObjectImpl)cpBBTreeReindexObject,
	(cpSpatialIndexReindexQueryImpl)cpBBTreeReindexQuery,

	(cpSpatialIndexQueryImpl)cpBBTreeQuery,
	(cpSpatialIndexSegmentQueryImpl)cpBBTreeSegmentQuery,
};

static inline cpSpatialIndexClass *Klass(){return &klass;}


//MARK: Tree Optimization

static int
cpfcompare(const cpFloat *a, const cpFloat *b){
	return (*a < *b ? -1 : (*b < *a ? 1 : 0));
}

static Node *
partitionNodes(cpBBTree *tree, Node **nodes, int count)
{
	if(count == 1){
		return nodes[0];
	} else if(count == 2) {
		return NodeNew(tree, nodes[0], nodes[1]);
	}

	// Find the AABB for these nodes
	cpBB bb = nodes[0]->bb;
	for(int i=1; i<count; i++) bb = cpBBMerge(bb, nodes[i]->bb);

	// Split it on it's longest axis
	cpBool splitWidth = (bb.r - bb.l > bb.t - bb.b);

	// Sort the bounds and use the median as the splitting point
	cpFloat *bounds = (cpFloat *)cpcalloc(count*2, sizeof(cpFloat));
	if(splitWidth){
		for(int i=0; i<count; i++){
			bounds[2*i + 0] = nodes[i]->bb.l;
			bounds[2*i + 1] = nodes[i]->bb.r;
		}
	} else {
		for(int i=0; i<count; i++){
			bounds[2*i + 0] = nodes[i]->bb.b;
			bounds[2*i + 1] = nodes[i]->bb.t;
		}
	}

	qsort(bounds, count*2, sizeof(cpFloat), (int (*)(const void *, const void *))cpfcompare);
	cpFloat split = (bounds[count - 1] + bounds[count])*0.5f; // use the medain as the split
	cpfree(bounds);

	// Generate the child BBs
	cpBB a = bb, b = bb;
	if(splitWidth) a.r = b.l = split; else a.t = b.b = split;

	// Partition the nodes
	int right = count;
	for(int left=0; left < right;){
		Node *node = nodes[left];
		if(cpBBMergedArea(node->bb, b) < cpBBMergedArea(node->bb, a)){
//		if(cpBBProximity(node->bb, b) < cpBBProximity(node->bb, a)){
			right--;
			nodes[left] = nodes[right];
			nodes[right] = node;
		} else {
			left++;
		}
	}

	if(right == count){
		Node *node = NULL;
		for(int i=0; i<count; i++) node = SubtreeInsert(node, nodes[i], tree);
		return node;
	}

	// Recurse and build the node!
	return NodeNew(tree,
		partitionNodes(tree, nodes, right),
		partitionNodes(tree, nodes + right, count - right)
	);
}

// static void
// cpBBTreeOptimizeIncremental(cpBBTree *tree, int passes)
//{
//	for(int i=0; i<passes; i++){
//		Node *root = tree->root;
//		Node *node = root;
//		int bit = 0;
//		unsigned int path = tree->opath;
//
//		while(!NodeIsLeaf(node)){
//			node = (path&(1<<bit) ? node->a : node->b);
//			bit = (bit + 1)&(sizeof(unsigned int)*8 - 1);
//		}
//
//		root = subtreeRemove(root, node, tree);
//		tree->root = subtreeInsert(root, node, tree);
//	}
// }

void
cpBBTreeOptimize(cpSpatialIndex *index)
{
	if(index->klass != &klass){
		cpAssertWarn(cpFalse, "Ignoring cpBBTreeOptimize() call to non-tree spatial index.");
		return;
	}

	cpBBTree *tree = (cpBBTree *)index;
	Node *root = tree->root;
	if(!root) return;

	int count = cpBBTreeCount(tree);
	Node **nodes = (Node **)cpcalloc(count, sizeof(Node *));
	memcpy(nodes, tree->leafArray->arr, sizeof(Node *)*(size_t)count);

	SubtreeRecycle(tree, root);
	tree->root = partitionNodes(tree, nodes, count);
	cpfree(nodes);
}

//MARK: Debug Draw

//#define CP_BBTREE_DEBUG_DRAW
#ifdef CP_BBTREE_DEBUG_DRAW
#include "OpenGL/gl.h"
#include "OpenGL/glu.h"
#include <GLUT/glut.h>

static void
NodeRender(Node *node, int depth)
{
	if(!NodeIsLeaf(node) && depth <= 10){
		NodeRender(node->a, depth + 1);
		NodeRender(node->b, depth + 1);
	}

	cpBB bb = node->bb;

	//	GLfloat v = depth/2.0f;
	//	glColor3f(1.0f - v, v, 0.0f);
	glLineWidth(cpfmax(5.0f - depth, 1.0f));
	glBegin(GL_LINES); {
		glVertex2f(bb.l, bb.b);
		glVertex2f(bb.l, bb.t);

		glVertex2f(bb.l, bb.t);
		glVertex2f(bb.r, bb.t);

		glVertex2f(bb.r, bb.t);
		glVertex2f(bb.r, bb.b);

		glVertex2f(bb.r, bb.b);
		glVertex2f(bb.l, bb.b);
	}; glEnd();
}

void
cpBBTreeRenderDebug(cpSpatialIndex *index){
	if(index->klass != &klass){
		cpAssertWarn(cpFalse, "Ignoring cpBBTreeRenderDebug() call to non-tree spatial index.");
		return;
	}

	cpBBTree *tree = (cpBBTree *)index;
	if(tree->root) NodeRender(tree->root, 0);
}
#endif
