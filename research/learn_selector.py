import pandas as pd, numpy as np
from scipy.optimize import minimize
d=pd.read_csv('hyp4.csv')
d['hit']=(d.err<0.3).astype(float)
cats=['walking','running','jumping','boxing','climbing']
L=lambda v: np.log(np.clip(v,1e-9,None))
d['lo']=L(d.objective); d['lb']=L(d.bonedev)
d['free']=(d.anchor<0).astype(float)
d['rk']=np.where(d.free>0, d.run-16, d.run)
d['dens']=d.pbest/54
d['padens']=np.where(d.free>0,0,d.pa/54-d.pbest/54)
d['aelev']=np.abs(d.elev)/30; d['aroll']=np.abs(d.roll)/30
d['lsc']=L(d.scale)
d['lrk']=np.log1p(d.rk)
d['dep']=np.where(d.free>0,0,d.depth)
d['lr2']=L(d.br2+1e-6); d['lm1']=L(d.bm1+1e-6)
def subset(na, nf):
    return d[((d.free==0)&(d.run<na)) | ((d.free>0)&(d.run>=16)&(d.run<16+nf))].copy()
def rate(x, score):
    x=x.assign(s=score)
    sel=x.loc[x.groupby(['round','pose']).s.idxmin()]
    g=sel.groupby(['category','round']).hit.mean().groupby('category').mean()
    return [round(100*v,1) for v in g.reindex(cats)], round(100*g.mean(),1)
def fit(x, feats, l2=1e-3):
    X=x[feats].values; grp=x.groupby(['round','pose']).ngroup().values
    hit=x.hit.values; ng=grp.max()+1
    has=np.bincount(grp, weights=hit, minlength=ng)>0
    # weight per pose: balance rounds equally
    def f(w):
        s=-(X@w)  # lower score = better; logit = -score
        m=np.full(ng,-np.inf); np.maximum.at(m,grp,s)
        e=np.exp(s-m[grp])
        Z=np.bincount(grp,weights=e,minlength=ng); H=np.bincount(grp,weights=e*hit,minlength=ng)
        ll=np.log(H[has])-np.log(Z[has])
        # gradient: d/ds of log H - log Z = e*hit/H - e/Z ; ds/dw=-X
        gs=np.where(has[grp], e*hit/np.where(H[grp]>0,H[grp],1) - e/Z[grp], 0)
        g=-(X.T@gs)
        n=has.sum()
        return -ll.sum()/n + l2*w@w, -g/n + 2*l2*w
    w0=np.zeros(len(feats)); w0[0]=1
    r=minimize(f,w0,jac=True,method='L-BFGS-B')
    return r.x
base=['lo','lb','dens']
sets={'base':base,'+free':base+['free'],'+free,rk':base+['free','lrk'],
 'all':base+['free','lrk','padens','aelev','aroll','lsc','dep','cam','lr2','lm1']}
for k,(na,nf) in {'plcr_hybrid':(8,8),'sparse_hybrid':(0,16)}.items():
    x=subset(na,nf)
    print(k,'handmade',rate(x, x.lo+x.lb+0.8*x.dens))
    for name,feats in sets.items():
        if k=='sparse_hybrid': feats=[f for f in feats if f not in ('free','padens','dep')]
        sc=np.zeros(len(x))
        for r in sorted(x['round'].unique()):
            tr=x['round']!=r
            w=fit(x[tr],feats)
            sc[~tr.values]=x[~tr][feats].values@w
        wall=fit(x,feats)
        print(' ',name,'cv',rate(x,sc),'w',np.round(wall/wall[0],2))
